"""What a run writes beyond its data: figures, the animation, the report page, the paper's figures.

``plots`` (the figures of a run), ``animate`` (the 3-D animation), ``report_page`` (one
self-contained interactive HTML page), ``paper_figures`` (Figs. 3-17).  They read results and
scenarios; campaigns and commands use them, never the other way round.
"""
