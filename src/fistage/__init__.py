from . import compilelock

__version__ = "0.1.0"

# processes sharing numba's cache compile each kernel once, not each for itself (fistage.compilelock)
compilelock.install()
