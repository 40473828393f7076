"""The recording server of ``hopperid review --serve-web``: the file over plain HTTP to the
viewer's page (another origin), nothing else."""

from __future__ import annotations

import urllib.error
import urllib.parse
import urllib.request

import pytest

from hopperid.review.serve import file_server, viewer_url


def test_the_recording_is_served_to_another_origin_and_nothing_else(tmp_path):
    rrd = tmp_path / "review 1.rrd"
    rrd.write_bytes(bytes(range(256)) * 400)
    (tmp_path / "secret.txt").write_text("not served")
    with file_server(rrd) as url:
        assert url.startswith("http://127.0.0.1:") and url.endswith("/review%201.rrd")
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.read() == rrd.read_bytes()
            assert response.headers["Access-Control-Allow-Origin"] == "*"
        for other in ("secret.txt", "", "review%201.rrd/../secret.txt"):
            with pytest.raises(urllib.error.HTTPError, match="404"):
                urllib.request.urlopen(f"{url.rsplit('/', 1)[0]}/{other}", timeout=10)
    with pytest.raises(urllib.error.URLError):        # closed with the block
        urllib.request.urlopen(url, timeout=5)


def test_viewer_url_opens_the_recording_url():
    url = viewer_url(9090, "http://127.0.0.1:8000/review%201.rrd")
    assert url.startswith("http://127.0.0.1:9090/?url=") and " " not in url
    assert urllib.parse.unquote(url.split("url=", 1)[1]) == "http://127.0.0.1:8000/review%201.rrd"
