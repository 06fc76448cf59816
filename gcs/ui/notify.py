"""Notifications that say why something failed (viser shows them per client)."""

from __future__ import annotations


def notify(server, title: str, body: str, color: str = "red", client=None, auto_close: float | None = 8.0) -> None:
    clients = [client] if client is not None else list(server.get_clients().values())
    for c in clients:
        try:
            c.add_notification(title, body, color=color, auto_close_seconds=auto_close)
        except Exception:  # a tab that closed meanwhile
            pass
