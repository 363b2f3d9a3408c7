"""Sweeps at scale: a function over chunks of samples or seeds, mapped with dask.distributed.

One layer for every embarrassingly parallel sweep of the planners (today: SKIP's Algorithm
1 sampling and checking in :mod:`gen.planners.skip`, the throw kind's seeded timing-noise
trials in :mod:`gen.planners.throw`, and the reconstruction study's explorations over
(noise, seed) in :mod:`gen.reconstruct.study`):

- :mod:`gen.sweep.stream` — the seeded sample stream, defined per sample index: blocks of
  :data:`BLOCK` samples seeded by ``numpy.random.SeedSequence(seed).spawn``; a chunk is a run
  of whole blocks and carries seeds, never samples. Results are bit-identical whatever the
  chunk size, the number of workers or the scheduling.
- :mod:`gen.sweep.kernels` — generated kernels reach the workers as their module folder
  (:class:`KernelRef`, loaded there by :func:`gen.runtime.load_kernels`).
- :mod:`gen.sweep.run` — where chunks run: ``serial`` (no dask), a LocalCluster started and
  closed by the sweep (one thread per worker process, no dashboard), or an existing
  scheduler (``scheduler=`` or ``$NHGEN_SCHEDULER``).
- :mod:`gen.sweep.progress` — the client's progress line (samples or trials done, feasible
  samples or hits so far, ETA).

Nothing here knows about a planner; dask is imported only when a cluster is used.
"""

from .kernels import KernelRef, kernel_ref
from .progress import ProgressLine, format_eta
from .run import ENV_SCHEDULER, Sweep, SweepError, SweepOptions, local_cluster, machine_workers, open_sweep, resolve_mode
from .stream import BLOCK, Chunk, block_slices, check_chunk_size, draw_normal, draw_uniform, make_chunks

__all__ = ["BLOCK", "Chunk", "make_chunks", "block_slices", "draw_uniform", "draw_normal", "check_chunk_size", "KernelRef", "kernel_ref",
           "SweepOptions", "Sweep", "SweepError", "open_sweep", "local_cluster", "resolve_mode", "machine_workers", "ENV_SCHEDULER",
           "ProgressLine", "format_eta"]
