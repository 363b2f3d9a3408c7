"""The seeded sample stream of a sweep, defined per sample index (independent of chunking).

Sample ``i`` of a sweep of ``n`` samples under ``seed`` belongs to *block* ``b = i // BLOCK``;
block ``b`` draws its rows from ``numpy.random.default_rng(children[b])`` where ``children =
numpy.random.SeedSequence(seed).spawn(ceil(n / BLOCK))``. A *chunk* (the unit of work sent to a
worker) is a run of whole blocks and carries only its first index, its length and its
blocks' ``SeedSequence`` children — never the samples. So the same ``(seed, n)`` gives the
same samples whatever the chunk size, the number of workers or the order chunks run in.

    chunks = make_chunks(seed=0, n=25_000, chunk_size=10_000)   # 3 chunks: 10 000, 10 000, 5 000
    x = draw_uniform(chunks[1], lower, upper)                   # (10 000, k): samples 10 000 … 19 999
    z = draw_normal(chunks[1])                                  # (10 000,): standard normals, same blocks

A sweep whose per-sample work is batched (the throw trials integrate a block's throws as one
ODE system) batches by :func:`block_slices`, so that a sample's result depends on its block
only, never on the chunk it travelled in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["BLOCK", "Chunk", "make_chunks", "block_slices", "draw_uniform", "draw_normal", "check_chunk_size"]

BLOCK = 250  # samples per seed block: part of the stream's definition; chunk sizes are multiples of it


@dataclass(frozen=True)
class Chunk:
    """Samples ``start … start + count − 1`` of a sweep; ``seeds[j]`` seeds the block holding
    samples ``start + j·BLOCK …`` (the last block may be shorter: ``count`` says where it ends)."""

    index: int
    start: int
    count: int
    seeds: tuple


def check_chunk_size(chunk_size) -> int:
    """``chunk_size`` as an int, or ValueError: a whole number ≥ BLOCK and a multiple of it."""
    size = int(chunk_size)
    if size != chunk_size or size < BLOCK or size % BLOCK:
        raise ValueError(f"chunk size must be a positive multiple of {BLOCK} samples; got {chunk_size}")
    return size


def make_chunks(seed: int, n: int, chunk_size: int) -> list[Chunk]:
    """The chunks of a sweep of ``n`` samples under ``seed`` (see the module docstring)."""
    size = check_chunk_size(chunk_size)
    if int(n) != n or n < 0:
        raise ValueError(f"the number of samples must be a whole number >= 0; got {n}")
    n = int(n)
    children = np.random.SeedSequence(int(seed)).spawn(math.ceil(n / BLOCK))
    per_chunk = size // BLOCK
    chunks = []
    for index, first_block in enumerate(range(0, len(children), per_chunk)):
        start = first_block * BLOCK
        chunks.append(Chunk(index, start, min(size, n - start), tuple(children[first_block:first_block + per_chunk])))
    return chunks


def block_slices(chunk: Chunk) -> list[slice]:
    """The chunk's blocks as slices of its own rows: ``[0:250], [250:500], …`` (the last one
    ends at ``count``), one per entry of ``chunk.seeds``."""
    return [slice(j * BLOCK, min((j + 1) * BLOCK, chunk.count)) for j in range(len(chunk.seeds))]


def _block_rngs(chunk: Chunk):
    """(rows, the block's Generator) per block of the chunk."""
    return [(rows, np.random.default_rng(seq)) for rows, seq in zip(block_slices(chunk), chunk.seeds)]


def draw_uniform(chunk: Chunk, lower, upper) -> np.ndarray:
    """The chunk's samples (count, k), uniform in the box ``[lower, upper]`` (vectors of k):
    block b's rows are ``default_rng(seeds[b]).random((m, k))``, scaled to the box."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    rows = [rng.random((r.stop - r.start, lower.size)) for r, rng in _block_rngs(chunk)]
    unit = np.concatenate(rows) if rows else np.zeros((0, lower.size))
    return lower + (upper - lower) * unit


def draw_normal(chunk: Chunk) -> np.ndarray:
    """The chunk's standard normal draws (count,): block b's are
    ``default_rng(seeds[b]).standard_normal(m)``."""
    parts = [rng.standard_normal(r.stop - r.start) for r, rng in _block_rngs(chunk)]
    return np.concatenate(parts) if parts else np.zeros(0)
