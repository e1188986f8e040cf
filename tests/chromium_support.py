"""One headless Chromium for the report's layout tests, driven over the DevTools pipe.

Starting Chromium costs about as much CPU as rendering the report once, so the tests share
one browser (``--remote-debugging-pipe``: DevTools Protocol messages, NUL-terminated JSON,
read from fd 3 and written to fd 4) and open one tab per page, at the window size each
check needs. Every page is a ``file://`` URL; the browser has no network to speak of.
"""

from __future__ import annotations

import base64
import json
import os
import select
import subprocess
import time
from pathlib import Path
from typing import Any

__all__ = ["Browser"]


class Browser:
    """A headless Chromium process with one DevTools connection."""

    def __init__(self, binary: str, profile: Path, timeout: float = 120.0) -> None:
        to_child, self._write = os.pipe()
        self._read, from_child = os.pipe()
        self.timeout = timeout

        def wire() -> None:  # in the child: the DevTools pipe on fds 3 (in) and 4 (out)
            high_in, high_out = os.dup(to_child), os.dup(from_child)
            os.dup2(high_in, 3)
            os.dup2(high_out, 4)

        self.proc = subprocess.Popen(
            [
                binary,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-component-update",
                "--no-first-run",
                "--disable-sync",
                f"--user-data-dir={profile}",
                "--remote-debugging-pipe",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            preexec_fn=wire,
            pass_fds=(3, 4),
        )
        os.close(to_child)
        os.close(from_child)
        self._buffer = b""
        self._next_id = 0

    def _send(self, method: str, params: dict[str, Any], session: str | None) -> int:
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method, "params": params}
        if session is not None:
            message["sessionId"] = session
        os.write(self._write, json.dumps(message).encode() + b"\0")
        return self._next_id

    def _receive(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._read], [], [], left)[0]:
                raise TimeoutError("chromium did not answer in time")
            chunk = os.read(self._read, 1 << 16)
            if not chunk:
                raise RuntimeError("chromium closed its DevTools pipe")
            self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        message: dict[str, Any] = json.loads(raw)
        return message

    def call(
        self, method: str, params: dict[str, Any] | None = None, session: str | None = None
    ) -> dict[str, Any]:
        """Send one command and return its result (events on the way are dropped)."""
        wanted = self._send(method, params or {}, session)
        deadline = time.monotonic() + self.timeout
        while True:
            message = self._receive(deadline)
            if message.get("id") == wanted:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                result: dict[str, Any] = message.get("result", {})
                return result

    def _open(self, page: Path, width: int, height: int) -> tuple[str, str]:
        """A new tab of ``width`` x ``height`` px showing ``page``, loaded: its target
        and session."""
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"
        ]
        self.call(
            "Emulation.setDeviceMetricsOverride",
            {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
            session,
        )
        self.call("Page.enable", {}, session)
        self._send("Page.navigate", {"url": page.resolve().as_uri()}, session)
        deadline = time.monotonic() + self.timeout
        while True:
            message = self._receive(deadline)
            if message.get("method") == "Page.loadEventFired" and message.get("sessionId") == (
                session
            ):
                return target, session

    def _evaluate(self, session: str, expression: str) -> Any:
        result = self.call(
            "Runtime.evaluate",
            {"expression": expression, "returnByValue": True, "awaitPromise": True},
            session,
        )
        return result["result"].get("value")

    def dom(self, page: Path, width: int, height: int, ready: str) -> str:
        """The serialized DOM of ``page`` once the JavaScript expression ``ready`` holds."""
        target, session = self._open(page, width, height)
        deadline = time.monotonic() + self.timeout
        while not self._evaluate(session, f"Boolean({ready})"):
            if time.monotonic() > deadline:
                raise TimeoutError(f"{page.name}: {ready} never held")
            time.sleep(0.05)
        html: str = self._evaluate(session, "document.documentElement.outerHTML")
        self.call("Target.closeTarget", {"targetId": target})
        return html

    def screenshot(self, page: Path, png: Path, width: int, height: int) -> None:
        """A PNG of ``page``'s first ``width`` x ``height`` px."""
        target, session = self._open(page, width, height)
        data = self.call("Page.captureScreenshot", {"format": "png"}, session)["data"]
        png.write_bytes(base64.b64decode(data))
        self.call("Target.closeTarget", {"targetId": target})

    def close(self) -> None:
        """End the browser and wait for it (its CPU is counted where it is waited for)."""
        try:
            self.call("Browser.close")
        except RuntimeError:
            pass  # it closed the pipe before answering: it is ending
        except (TimeoutError, OSError):
            self.proc.kill()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._write)
        os.close(self._read)
