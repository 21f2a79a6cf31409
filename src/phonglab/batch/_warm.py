"""What a local worker process would do first, done once by the forkserver that forks them (its preload).

Importing this module imports the renderer and the file writers and loads numba's lowering registries
(`numba.core.base.BaseContext.refresh`, which numba runs before its first compilation or cache load in a process
anyway; it imports ``numba.np.arraymath``, which imports ``scipy.linalg`` to look for a BLAS): about 0.6 s that
each worker would otherwise spend before its first render. It starts no thread and launches no compiled
kernel, so the processes forked afterwards are as safe as those forked from a bare interpreter.
"""

from numba.core.registry import cpu_target

from .. import output, render  # noqa: F401  (imported for the workers)

cpu_target.target_context.refresh()
