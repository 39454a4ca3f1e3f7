"""A Dask scheduler address nothing answers at (meshgrasp.dataset._dask_cluster)."""

from __future__ import annotations

import socket

import pytest

pytest.importorskip("distributed")


def test_a_scheduler_that_does_not_answer_is_named_with_what_to_do():
    import dask

    from meshgrasp.dataset._dask_cluster import dask_client

    with socket.socket() as s:  # a port no one listens on once it is closed
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    with dask.config.set({"distributed.comm.timeouts.connect": "0.3s"}), \
            pytest.raises(OSError) as info:
        dask_client(address, 1)
    message = str(info.value)
    assert message.startswith(f"scheduler: could not connect to the Dask scheduler at "
                              f"{address} (")
    assert "dask scheduler" in message
