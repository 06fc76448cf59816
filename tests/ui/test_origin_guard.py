"""The page's WebSocket accepts only its own origin (issue 15): a forged
`Origin: http://evil.example` and a rebinding `Host` get 403, never 101; the page's
own origin, a header-less tool and an --allow-origin origin get 101. Real viser
server on 127.0.0.1, raw HTTP handshakes."""

import base64
import os
import socket

import pytest

from gcs.link.transport import free_port
from gcs.ui.origin_guard import OriginPolicy, normalize_origin, viser_server


@pytest.fixture(scope="module")
def server():
    port = free_port()
    srv = viser_server("127.0.0.1", port, ["https://gcs.example:8443"], label="test", verbose=False)
    yield srv.get_port()
    srv.stop()


def handshake(port, host=None, origin=None, upgrade=True) -> str:
    """The status line the server answers a request with."""
    lines = ["GET / HTTP/1.1", f"Host: {host or f'127.0.0.1:{port}'}"]
    if upgrade:
        key = base64.b64encode(os.urandom(16)).decode()
        lines += ["Upgrade: websocket", "Connection: Upgrade", f"Sec-WebSocket-Key: {key}",
                  "Sec-WebSocket-Version: 13", "Sec-WebSocket-Protocol: viser-v1"]
    if origin is not None:
        lines.append(f"Origin: {origin}")
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        data = b""
        while b"\r\n" not in data:
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
    return data.split(b"\r\n", 1)[0].decode()


def test_forged_origin_refused(server):
    status = handshake(server, origin="http://evil.example")
    assert status.startswith("HTTP/1.1 403"), status


def test_own_origin_accepted(server):
    assert handshake(server, origin=f"http://127.0.0.1:{server}").startswith("HTTP/1.1 101")
    assert handshake(server, host=f"localhost:{server}", origin=f"http://localhost:{server}").startswith("HTTP/1.1 101")


def test_origin_of_another_port_refused(server):
    # same host, another port: another origin (another local web app)
    assert handshake(server, origin=f"http://127.0.0.1:{server + 1}").startswith("HTTP/1.1 403")
    assert handshake(server, origin="null").startswith("HTTP/1.1 403")


def test_dns_rebinding_host_refused(server):
    # evil.example resolved to 127.0.0.1: the browser sends its own name as Host
    assert handshake(server, host=f"evil.example:{server}", origin=f"http://evil.example:{server}").startswith("HTTP/1.1 403")
    assert handshake(server, host=f"evil.example:{server}", upgrade=False).startswith("HTTP/1.1 403")
    assert handshake(server, upgrade=False).startswith("HTTP/1.1 200")  # the page itself still loads


def test_allowed_origin_and_tools(server):
    assert handshake(server, origin="https://gcs.example:8443").startswith("HTTP/1.1 101")
    assert handshake(server, origin=None).startswith("HTTP/1.1 101")  # not a browser


def test_policy_and_origin_syntax():
    p = OriginPolicy("127.0.0.1", [])
    assert p.refusal({"Host": "[::1]:8080", "Upgrade": "websocket", "Origin": "http://[::1]:8080"}) is None
    assert p.refusal({"Host": "127.0.0.1:8080", "Upgrade": "websocket", "Origin": "http://127.0.0.1:8080.evil.example"})
    assert p.refusal({"Host": ""}) is not None
    assert normalize_origin("HTTP://Example.com:80/") == "http://example.com:80"
    for bad in ("example.com", "ftp://x", "http://x/path", "http://u@x"):
        with pytest.raises(ValueError):
            normalize_origin(bad)
