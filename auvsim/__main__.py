import sys

try:
    from .commands.cli import main
except KeyboardInterrupt:  # Ctrl-C before the command's handlers are installed (auvsim.interrupts)
    print("auvsim: interrupted (Ctrl-C)", file=sys.stderr)
    sys.exit(130)

sys.exit(main())
