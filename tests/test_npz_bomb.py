"""Issue #25 row 19: a small ``.npz`` that would expand into gigabytes (a zip bomb) is refused
before anything is loaded; members that do not fit together are refused from their headers."""
import io
import tracemalloc
import zipfile

import numpy as np
import pytest

from armctl.base.npz import NpzError, npz_headers, read_npz


def _bomb(path, elements: int) -> None:
    """A deflated ``t.npy`` of ``elements`` zeros, written in chunks (a few MB on disk)."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False,
                                                  "shape": (elements,)})
    chunk = bytes(8 << 20)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        with z.open("t.npy", "w", force_zip64=True) as member:
            member.write(header.getvalue())
            left = 8 * elements
            while left:
                member.write(chunk[:min(left, len(chunk))])
                left -= min(left, len(chunk))
        for name in ("q", "q_ref"):
            z.writestr(f"{name}.npy", _npy(np.zeros((3, 2))))


def _npy(array) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, array)
    return buffer.getvalue()


def test_a_zip_bomb_is_refused_before_it_is_loaded(tmp_path):
    path = tmp_path / "bomb.npz"
    _bomb(path, 2 * 10**7)  # 160 MB of zeros in well under 1 MB
    assert path.stat().st_size < 1 << 20
    tracemalloc.start()
    with pytest.raises(NpzError, match="a zip bomb"):
        read_npz(path, max_ratio=100)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 20 << 20


def test_animate_refuses_a_bomb_in_one_line_without_loading_it(tmp_path, capsys):
    from sim.animate import main

    path = tmp_path / "bomb.npz"
    _bomb(path, 2 * 10**7)
    tracemalloc.start()
    with pytest.raises(SystemExit) as exc:
        main([str(path), "--out", str(tmp_path / "x.gif")])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1, err
    assert peak < 20 << 20 and not (tmp_path / "x.gif").exists()


def test_headers_are_read_without_the_data(tmp_path):
    path = tmp_path / "a.npz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("t.npy", _npy(np.arange(5.0)))
        z.writestr("q.npy", _npy(np.zeros((5, 2), dtype="<f4")))
    headers = npz_headers(path)
    assert headers["t"] == ((5,), np.dtype("<f8")) and headers["q"] == ((5, 2), np.dtype("<f4"))
