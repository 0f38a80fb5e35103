project('auvsim', 'c',
  version : '0.2.0',
  meson_version : '>=1.1',
  default_options : ['buildtype=release', 'optimization=2', 'c_std=c99', 'warning_level=1'])

py = import('python').find_installation(pure : false)

# The generated C is compiled as is (never edited); symbols stay hidden so
# that names like `step` cannot clash with the C library or other extensions.
hidden = ['-fvisibility=hidden']
cc = meson.get_compiler('c')
# No fused multiply-adds: the loop's shaped start (exo_fill) and the monitor repeat NumPy's products and
# sums bit for bit, and the kernels' results must not depend on whether the target has FMA.
hidden += cc.get_supported_arguments(['-ffp-contract=off'])
# fmax and fmin as calls in the order the source writes them: C leaves fmax(+0, -0) and the NaN of two NaNs
# unspecified, and GCC takes the builtins as commutative (it may swap or merge fmax(a, b) and fmax(b, a)), so
# without this the kernels' zeros' signs would be the compiler's choice; the lanes steps write the C library's
# selection on vectors (derivation/lanes_c.py; tests/test_lanes.py holds them against these calls).
hidden += cc.get_supported_arguments(['-fno-builtin-fmax', '-fno-builtin-fmin'])
generated_warnings = cc.get_supported_arguments(['-Wno-unused-parameter', '-Wno-unused-variable',
                                                 '-Wno-unused-function', '-Wno-maybe-uninitialized'])

# The generated C files (one per variant family, derivation/codegen.py FAMILY_SOURCES; one per sensitivity
# variant and its tangent kernels), listed by the generator in generated/meson.build.
subdir('generated')

py.extension_module('_core',
  ['auvsim/core/_core.c'] + generated_core_sources,
  include_directories : include_directories('generated', 'auvsim/core'),
  c_args : hidden + generated_warnings,
  dependencies : py.dependency(),
  install : true,
  subdir : 'auvsim/core')

# The C library's elementary functions on arrays (auvsim/libm.py): numbers that enter the loop take
# them from libm, as the loop does, not from NumPy's SIMD-dispatched implementations.
py.extension_module('_libm', ['auvsim/_libm.c'],
  c_args : hidden,
  dependencies : py.dependency(),
  install : true,
  subdir : 'auvsim')

# The forward-sensitivity kernels of the tuning (derivation/sensitivity.py; docs/tuning.md), one
# generated file per variant so that they compile in parallel.
py.extension_module('_sensitivity',
  ['auvsim/tune/_sensitivity.c'] + generated_sensitivity_sources,
  include_directories : include_directories('generated', 'auvsim/core'),
  c_args : hidden + generated_warnings,
  dependencies : py.dependency(),
  install : true,
  subdir : 'auvsim/tune')

# Pure-Python packages: the runtime and the derivation (the fallback backend
# and `auvsim generate` build the CasADi functions from it).
install_dir = py.get_install_dir()
install_subdir('auvsim', install_dir : install_dir,
  exclude_files : ['core/_core.c', 'core/_loop_common.h', 'core/_lanes_loop.h', 'tune/_sensitivity.c', 'tune/_sensitivity_loops.h', '_libm.c'],
  exclude_directories : ['__pycache__', 'campaign/__pycache__', 'commands/__pycache__', 'core/__pycache__',
                         'outputs/__pycache__', 'plants/__pycache__', 'scenario/__pycache__', 'signals/__pycache__',
                         'tune/__pycache__'])
install_subdir('derivation', install_dir : install_dir,
  exclude_directories : ['__pycache__', 'symbolic/__pycache__'])
install_data('generated/manifest.json', 'generated/sensitivity_manifest.json',
  install_dir : install_dir / 'auvsim' / '_generated')
