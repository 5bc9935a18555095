"""A running ``alp3d live`` spoken to through raw websocket messages, the page's clamps
bypassed: out-of-range values change nothing and the planner goes on; on an exposed server a
client without the token changes nothing at all."""

from __future__ import annotations

import math
import re
import time

from tests.browser import free_port
from tests.raw_viser import RawViserClient, alp3d_process

APPLY = "Apply (next planning cycle)"
STEP = "Step one planning cycle"


def _status(c: RawViserClient) -> str:
    return next((t for t in c.texts() if t.startswith("**") and " episode " in t), "")


def _message(c: RawViserClient) -> str:
    return next((t for t in c.texts() if t.startswith(("not applied", "applied", "restarted",
                                                       "nothing"))), "")


def _cycles(c: RawViserClient) -> int:
    m = re.search(r"cycle (\d+) done", _status(c))
    return int(m.group(1)) if m else 0


def test_out_of_range_values_over_the_websocket_leave_a_working_planner() -> None:
    port = free_port()
    with alp3d_process("live", "--port", str(port), "--sims", "32", ready="alp3d live: open"):
        c = RawViserClient(f"ws://127.0.0.1:{port}")
        try:
            c.wait(lambda: _cycles(c) == 1, "the first planning cycle")
            for label, value, needle in (("seed", -1, "run.seed = -1"),
                                         ("budget (simulations)", 1e12, "budget_sims"),
                                         ("c (UCB, with F4)", math.nan, "MCTSConfig.c = nan"),
                                         ("D (depth)", 99, "MCTSConfig.depth = 99")):
                c.set(label, value)
                c.click(APPLY)
                c.wait(lambda n=needle: n in _message(c), f"the refusal of {label}={value}")
                assert _message(c).startswith("not applied"), _message(c)
                c.set(label, {"seed": 0, "budget (simulations)": 32, "c (UCB, with F4)": 0.02,
                              "D (depth)": 2}[label])
            assert "seed 0 episode 0" in _status(c)
            c.click(STEP)
            c.wait(lambda: _cycles(c) == 2, "a planning cycle after the bad values")
        finally:
            c.close()


def test_an_exposed_server_ignores_clients_without_its_token() -> None:
    port = free_port()
    with alp3d_process("live", "--port", str(port), "--expose", "--sims", "32",
                       ready="alp3d live: open") as (_proc, line):
        m = re.search(r"\?websocket=(ws://\S+/([\w-]+))", line)
        assert m is not None and len(m.group(2)) >= 16, line
        owner = RawViserClient(m.group(1))
        stranger = RawViserClient(f"ws://127.0.0.1:{port}")
        guesser = RawViserClient(f"ws://127.0.0.1:{port}/{m.group(2)[:-1]}x")
        try:
            owner.wait(lambda: _cycles(owner) == 1, "the first planning cycle")
            for c in (stranger, guesser):
                c.wait(lambda c=c: any(n.startswith("View only") for n in c.notifications),
                       "the view-only notice")
                c.set("seed", 7)
                c.click(APPLY)
                c.click(STEP)
                c.click("Restart episode")
            # Nothing to wait for when nothing may happen: give the server time to have acted
            # (a 32-simulation cycle and a redraw take well under a second here).
            time.sleep(3.0)
            assert _cycles(owner) == 1 and "seed 0 episode 0" in _status(owner), _status(owner)
            assert not owner.notifications
            owner.set("seed", 3)
            owner.click(APPLY)
            owner.wait(lambda: "seed 3 episode 0" in _status(owner), "the owner's change")
            stranger.wait(lambda: "seed 3 episode 0" in _status(stranger), "what viewers see")
            owner.click(STEP)
            owner.wait(lambda: _cycles(owner) == 1 and "seed 3" in _status(owner),
                       "the owner's planning cycle")
        finally:
            for c in (owner, stranger, guesser):
                c.close()
