"""The operator at the web page, as the loop's :class:`~covillm.cell.operator.Operator`.

The loop calls ``words``, ``answer`` and ``approve`` in its own thread; each tells the pages what
is awaited (``waiting``: ``words``, ``answer`` or ``approve``) and blocks until the page sends it
(:meth:`say`, :meth:`decide`) or the run is cancelled (:meth:`cancel`, e.g. by the e-stop) or
the wait times out: then each raises :class:`OperatorGone` (a ``CovillmError``), which the loop
ends as "stopped" with the arm stopped; nothing moves.
The operator holds no loop logic: what follows an answer is the loop's business.
"""

from __future__ import annotations

import queue
import threading

from covillm.cell.operator import Operator
from covillm.console.hub import Hub
from covillm.errors import CovillmError
from covillm.perception.detections import DetectionsFile
from covillm.planning.plan import Plan


class ConsoleError(CovillmError):
    """A console request that cannot be served (no run waiting for it, a run already going)."""


class OperatorGone(ConsoleError):  # noqa: N818  (the run was cancelled at the page)
    """The page cancelled the run while the loop waited for the operator."""


_CANCEL = object()


class WebOperator(Operator):
    """Words, answers and approvals typed at the console page."""

    def __init__(self, hub: Hub, timeout_s: float | None = None) -> None:
        self.hub = hub
        self.timeout_s = timeout_s
        self._inbox: queue.Queue[object] = queue.Queue()
        self._waiting: str | None = None
        self._lock = threading.Lock()
        self.cancelled = False

    @property
    def waiting(self) -> str | None:
        with self._lock:
            return self._waiting

    def _await(self, what: str) -> object:
        with self._lock:
            if self.cancelled:
                raise OperatorGone("the run was cancelled")
            self._waiting = what
        self.hub.publish({"kind": "waiting", "value": what})
        try:
            item = self._inbox.get(timeout=self.timeout_s)
        except queue.Empty:
            raise OperatorGone(f"no {what} from the page within {self.timeout_s} s") from None
        finally:
            with self._lock:
                self._waiting = None
            self.hub.publish({"kind": "waiting", "value": None})
        if item is _CANCEL:
            raise OperatorGone("the run was cancelled at the console")
        return item

    # -- the page's side ------------------------------------------------------------------------
    def say(self, text: str) -> None:
        """The operator's words or answer; refused when the loop is not waiting for words."""
        text = " ".join(str(text).split())
        if not text:
            raise ConsoleError("empty message")
        if self.waiting not in ("words", "answer"):
            raise ConsoleError("the loop is not waiting for words now")
        self._inbox.put(text)

    def decide(self, approved: bool) -> None:
        """Approve or reject the shown plan; refused when no plan waits for approval."""
        if self.waiting != "approve":
            raise ConsoleError("no plan is waiting for approval")
        self._inbox.put(bool(approved))

    def cancel(self) -> None:
        """Unblock the loop for good: every later wait ends the run without motion."""
        with self._lock:
            self.cancelled = True
        self._inbox.put(_CANCEL)

    # -- the loop's side ------------------------------------------------------------------------
    def words(self, detections: DetectionsFile) -> str:
        return str(self._await("words"))

    def answer(self, question: str) -> str | None:
        return str(self._await("answer"))

    def approve(self, plan: Plan) -> bool:
        return self._await("approve") is True
