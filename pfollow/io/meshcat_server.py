"""A Meshcat server bound to 127.0.0.1 only, on a chosen port.

meshcat's own ``meshcat-server`` listens on every interface and picks its port itself; this
module runs the same bridge (``meshcat.servers.zmqserver.ZMQWebSocketBridge``) on the loopback
interface. Run as ``python -m pfollow.io.meshcat_server --port 7000``; it prints ``zmq_url=...``
and ``web_url=...`` and serves until it is terminated. Exit status 3: the port is in use.
"""

from __future__ import annotations

import argparse
import contextlib
import sys

HOST = "127.0.0.1"
PORT_IN_USE = 3


def _bridge(port: int | None):
    import tornado.ioloop  # deferred, start-up: tornado.ioloop only when used

    # deferred, start-up: meshcat.servers.tree only when used
    from meshcat.servers.tree import SceneTree
    from meshcat.servers.zmqserver import (
        DEFAULT_FILESERVER_PORT,
        DEFAULT_ZMQ_PORT,
        ZMQWebSocketBridge,
        find_available_port,
    )  # deferred, start-up: meshcat.servers.zmqserver only when used

    class LoopbackBridge(ZMQWebSocketBridge):
        def __init__(self, port):  # the parent's __init__, bound to HOST
            self.host = HOST
            self.websocket_pool = set()
            self.app = self.make_app()
            self.ioloop = tornado.ioloop.IOLoop.current()
            (self.zmq_socket, self.zmq_stream, self.zmq_url), _ = find_available_port(
                lambda p: self.setup_zmq(f"tcp://{HOST}:{p}"), DEFAULT_ZMQ_PORT
            )
            if port is None:
                _, port = find_available_port(
                    lambda p: self.app.listen(p, address=HOST), DEFAULT_FILESERVER_PORT
                )
            else:
                self.app.listen(port, address=HOST)
            self.fileserver_port = port
            self.web_url = f"http://{HOST}:{port}/static/"
            self.tree = SceneTree()

    return LoopbackBridge(port)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, default=None)
    args = parser.parse_args(argv)
    try:
        bridge = _bridge(args.port)
    except OSError as exc:
        print(f"error: port {args.port} on {HOST}: {exc.strerror or exc}", file=sys.stderr)
        return PORT_IN_USE
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
