"""`stillpoint dataset get` against a local HTTP server (127.0.0.1) serving a generated archive:
download, resume after an interruption, checksums, server errors, extraction, layout check."""

from __future__ import annotations

import hashlib
import io
import json
import socket
import tarfile
import threading
import zipfile
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from fixtures import FIXTURE_CONFIG, write_tum
from stillpoint.cli import main as cli
from stillpoint.download.catalogue import Entry, load_catalogue
from stillpoint.download.fetch import TransferInterruptedError, dataset_root, extract
from stillpoint.download.get import GetOptions, get_dataset
from stillpoint.download.registry import Registry
from stillpoint.errors import StillpointError

NO_WAIT = dict(retry_delay_s=0.0)


class Server:
    """Serves `files` by path; can cut the next response short, ignore Range, or fail."""

    def __init__(self):
        self.files: dict[str, bytes] = {}
        self.cut_after: int | None = None  # the next response stops after this many body bytes
        self.ignore_range = False
        self.status: int | None = None
        self.ranges: list[str | None] = []
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_GET(self):
                server.ranges.append(self.headers.get("Range"))
                data = server.files.get(self.path)
                if server.status or data is None:
                    self.send_error(server.status or 404)
                    return
                start = 0
                if self.headers.get("Range") and not server.ignore_range:
                    start = int(self.headers["Range"].split("=")[1].split("-")[0])
                    self.send_response(206)
                    self.send_header("Content-Range", f"bytes {start}-{len(data) - 1}/{len(data)}")
                else:
                    self.send_response(200)
                body = data[start:]
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                if server.cut_after is not None:
                    self.wfile.write(body[: server.cut_after])
                    self.wfile.flush()
                    server.cut_after = None
                    self.connection.shutdown(socket.SHUT_RDWR)
                    return
                self.wfile.write(body)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def url(self, path: str) -> str:
        return f"http://127.0.0.1:{self.httpd.server_address[1]}{path}"

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def server():
    running = Server()
    yield running
    running.close()


def tum_archive(tmp_path: Path, frames: int = 6, seed: int = 0) -> bytes:
    """A TUM sequence as TUM publishes it: one top folder in a .tgz."""
    source = write_tum(tmp_path / f"src{seed}" / "rgbd_dataset_freiburg1_fixture", frames=frames, seed=seed)
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:gz") as archive:
        archive.add(source, arcname=source.name)
    return buffer.getvalue()


@pytest.fixture
def entry(tmp_path, server) -> Entry:
    config = tmp_path / "fixture.yaml"
    config.write_text(FIXTURE_CONFIG)
    server.files["/rgbd_dataset_freiburg1_fixture.tgz"] = tum_archive(tmp_path)
    return Entry("tum/fixture", server.url("/rgbd_dataset_freiburg1_fixture.tgz"), str(config))


def test_get_downloads_extracts_checks_the_layout_and_records_the_checksum(tmp_path, server, entry, binary):
    registry = Registry(tmp_path / "checksums.json")
    result = get_dataset(entry, tmp_path / "data", registry)
    served = server.files["/rgbd_dataset_freiburg1_fixture.tgz"]
    assert result.dataset == tmp_path / "data" / "tum_fixture" / "rgbd_dataset_freiburg1_fixture"
    assert result.layout == "passed (6 frames)" and result.checksum == "recorded"
    assert result.sha256 == hashlib.sha256(served).hexdigest() and result.size == len(served)
    recorded = json.loads((tmp_path / "checksums.json").read_text())["tum/fixture"]
    assert recorded["sha256"] == result.sha256 and recorded["size"] == len(served)
    assert not list((tmp_path / "data" / ".downloads").iterdir())  # the archive is removed
    again = get_dataset(
        entry, tmp_path / "data", Registry(tmp_path / "checksums.json"), GetOptions(force=True)
    )
    assert again.checksum == "registry"
    # The server now serves other bytes under the same name: the recorded size and checksum catch it.
    changed = bytearray(served)
    changed[len(changed) // 2] ^= 0xFF
    server.files["/rgbd_dataset_freiburg1_fixture.tgz"] = bytes(changed)
    with pytest.raises(
        StillpointError, match=r"does not match the expected .* the downloaded file was removed"
    ):
        get_dataset(entry, tmp_path / "data", Registry(tmp_path / "checksums.json"), GetOptions(force=True))
    server.files["/rgbd_dataset_freiburg1_fixture.tgz"] = served + b"tail"
    with pytest.raises(
        StillpointError, match=r"bytes received, \d+ expected; the downloaded file was removed"
    ):
        get_dataset(entry, tmp_path / "data", Registry(tmp_path / "checksums.json"), GetOptions(force=True))
    assert not list((tmp_path / "data" / ".downloads").iterdir())
    assert result.dataset.is_dir()  # the earlier, good extraction is untouched
    with pytest.raises(StillpointError, match="already exists; --force"):
        get_dataset(entry, tmp_path / "data", registry)


def test_an_interrupted_transfer_resumes_where_it_stopped(tmp_path, server, entry, binary):
    served = server.files["/rgbd_dataset_freiburg1_fixture.tgz"]
    server.cut_after = len(served) // 2
    registry = Registry(tmp_path / "checksums.json")
    with pytest.raises(TransferInterruptedError, match="run the same command again to resume"):
        get_dataset(entry, tmp_path / "data", registry, GetOptions(retries=0, **NO_WAIT))
    part = tmp_path / "data" / ".downloads" / "rgbd_dataset_freiburg1_fixture.tgz.part"
    assert part.stat().st_size == len(served) // 2 and not (tmp_path / "data" / "tum_fixture").exists()
    result = get_dataset(entry, tmp_path / "data", registry, GetOptions(retries=0, **NO_WAIT))
    assert server.ranges[-1] == f"bytes={len(served) // 2}-"  # asked only for the rest
    assert result.resumed_from == len(served) // 2 and result.sha256 == hashlib.sha256(served).hexdigest()
    assert result.layout == "passed (6 frames)"
    # Within one call: cut, then resumed by the retry.
    server.cut_after = 1000
    within = get_dataset(
        entry, tmp_path / "again", Registry(tmp_path / "c2.json"), GetOptions(retries=1, **NO_WAIT)
    )
    assert within.sha256 == hashlib.sha256(served).hexdigest() and server.ranges[-1] == "bytes=1000-"


def test_a_server_that_ignores_the_range_is_downloaded_again_whole(tmp_path, server, entry):
    served = server.files["/rgbd_dataset_freiburg1_fixture.tgz"]
    server.cut_after = 3000
    registry = Registry(tmp_path / "checksums.json")
    with pytest.raises(TransferInterruptedError):
        get_dataset(entry, tmp_path / "data", registry, GetOptions(retries=0, check_layout=False, **NO_WAIT))
    server.ignore_range = True
    result = get_dataset(entry, tmp_path / "data", registry, GetOptions(retries=0, check_layout=False))
    assert result.sha256 == hashlib.sha256(served).hexdigest()


def test_wrong_checksum_and_server_errors_are_clear_and_leave_nothing(tmp_path, server, entry):
    wrong = Entry(entry.name, entry.url, entry.config, sha256="0" * 64)
    with pytest.raises(StillpointError, match="does not match the expected 0000"):
        get_dataset(wrong, tmp_path / "data", Registry(tmp_path / "c.json"))
    assert (
        not list((tmp_path / "data" / ".downloads").iterdir())
        and not (tmp_path / "data" / "tum_fixture").exists()
    )
    server.status = 500
    with pytest.raises(StillpointError, match="the server answered HTTP 500"):
        get_dataset(entry, tmp_path / "data", Registry(tmp_path / "c.json"), GetOptions(**NO_WAIT))
    server.status = None
    missing = Entry("tum/missing", server.url("/nothing.tgz"), entry.config)
    with pytest.raises(StillpointError, match="HTTP 404"):
        get_dataset(missing, tmp_path / "data", Registry(tmp_path / "c.json"))
    closed = Entry("tum/closed", "http://127.0.0.1:9/x.tgz", entry.config)  # nothing listens on port 9
    with pytest.raises(StillpointError, match="cannot connect"):
        get_dataset(closed, tmp_path / "data", Registry(tmp_path / "c.json"), GetOptions(retries=0))
    assert not (tmp_path / "data" / "tum_fixture").exists()


def test_archives_are_extracted_safely_and_the_dataset_folder_is_found(tmp_path):
    evil = tmp_path / "evil.zip"
    with zipfile.ZipFile(evil, "w") as bundle:
        bundle.writestr("../outside.txt", "x")
    with pytest.raises(StillpointError, match="outside the output folder"):
        extract(evil, tmp_path / "evil")
    assert not (tmp_path / "outside.txt").exists() and not (tmp_path / "evil").exists()
    euroc = tmp_path / "V1_01_easy.zip"  # EuRoC zips hold mav0/ at the top
    with zipfile.ZipFile(euroc, "w") as bundle:
        bundle.writestr("mav0/cam0/data.csv", "#timestamp,filename\n")
        bundle.writestr("__MACOSX/._mav0", "")
    folder = extract(euroc, tmp_path / "euroc")
    assert dataset_root(folder) == folder and not (folder / "__MACOSX").exists()
    damaged = tmp_path / "damaged.tgz"
    damaged.write_bytes(tum_archive(tmp_path)[:500])
    with pytest.raises(StillpointError, match="damaged"):
        extract(damaged, tmp_path / "damaged")


def test_catalogue_and_cli(tmp_path, capsys, server, entry):
    names = load_catalogue()
    assert {"tum/fr3_walking_xyz", "tum/fr2_desk_with_person", "bonn/crowd", "euroc/V1_01_easy"} <= set(names)
    assert len([n for n in names if n.startswith("bonn/")]) == 26  # the 24 dynamic + 2 static sequences
    assert names["tum/fr1_rpy"].url.endswith("/freiburg1/rgbd_dataset_freiburg1_rpy.tgz")
    assert cli.main(["dataset", "list", "walking"]) == 0
    assert "tum/fr3_walking_halfsphere" in capsys.readouterr().out
    assert cli.main(["dataset", "get", "tum/fr1_rpyy", "--out", str(tmp_path)]) == 1
    assert "did you mean tum/fr1_rpy" in capsys.readouterr().err
    catalogue = tmp_path / "mirror.yaml"
    catalogue.write_text(f"- name: {entry.name}\n  url: {entry.url}\n  config: {entry.config}\n")
    checksums = tmp_path / "sums.json"
    command = ["dataset", "get", entry.name, "--out", str(tmp_path / "d"), "--catalogue", str(catalogue)]
    assert cli.main([*command, "--checksums", str(checksums)]) == 0
    out = capsys.readouterr().out
    assert "layout:   passed (6 frames)" in out and f"--config {entry.config}" not in out
    assert "rgbd_dataset_freiburg1_fixture" in out
    catalogue.write_text("- name: x\n  link: y\n")
    assert cli.main(["dataset", "list", "--catalogue", str(catalogue)]) == 1
    assert "needs name and url" in capsys.readouterr().err
