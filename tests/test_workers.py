"""inei.workers: every piece of work is done once, by the worker that owns it, on numba's thread count."""
import numpy as np
import pytest
from numba import get_num_threads, njit

from inei.workers import run_workers, share, take_next, worker_count


@njit(nogil=True, cache=False)
def _mark(worker, count, owner, counts):
    for i in range(worker, owner.shape[0], count):
        owner[i] = worker
        counts[i] += 1


@pytest.mark.parametrize("pieces", [0, 1, 2, 7, 100])
def test_each_piece_is_done_once_by_its_worker(pieces):
    owner, counts = np.full(pieces, -1, np.int64), np.zeros(pieces, np.int64)
    run_workers(_mark, pieces, owner, counts)
    workers = worker_count(pieces)
    assert workers == max(1, min(get_num_threads(), pieces))
    assert np.all(counts == 1)
    assert np.array_equal(owner, np.arange(pieces) % workers)


def test_a_worker_that_fails_raises_here():
    def failing(worker, count):
        if worker == count - 1:
            raise RuntimeError(f"worker {worker}")

    with pytest.raises(RuntimeError, match="worker"):
        run_workers(failing, 8)


@njit(nogil=True, cache=False)
def _mark_share(worker, count, owner, counts):
    start, stop = share(worker, count, owner.shape[0])
    for i in range(start, stop):
        owner[i] = worker
        counts[i] += 1


@njit(nogil=True, cache=False)
def _mark_taken(worker, count, next_piece, owner, counts):
    piece = take_next(next_piece)
    while piece < owner.shape[0]:
        owner[piece] = worker
        counts[piece] += 1
        piece = take_next(next_piece)


@pytest.mark.parametrize("pieces", [0, 1, 2, 7, 1000])
def test_contiguous_shares_cover_every_piece_once(pieces):
    owner, counts = np.full(pieces, -1, np.int64), np.zeros(pieces, np.int64)
    run_workers(_mark_share, pieces, owner, counts)
    assert np.all(counts == 1)
    assert np.all(np.diff(owner) >= 0)   # each worker's pieces in one run, in worker order


@pytest.mark.parametrize("pieces", [0, 1, 7, 20000])
def test_workers_taking_pieces_from_a_counter_do_each_once(pieces):
    owner, counts = np.full(pieces, -1, np.int64), np.zeros(pieces, np.int64)
    next_piece = np.zeros(1, np.int64)
    run_workers(_mark_taken, pieces, next_piece, owner, counts)
    assert np.all(counts == 1) and np.all(owner >= 0)
    assert next_piece[0] == pieces + worker_count(pieces)   # each worker's last take found nothing left
