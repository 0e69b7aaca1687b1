"""The drive's reading of the controller's clock: which packets feed its offset and the watchdog, and
how far one period's packets may move it (the server's packet intake, with the port replaced by a list)."""

from __future__ import annotations

import pytest

import etzd
from etzd.realtime import codec as C
from etzd.realtime.keys import new_key, read_key
from etzd.realtime.server import ACQUIRE_S, MAX_SLEW, DriveServer, _Session

TAU = 5e-4
SLEW_NS = round(TAU * 1e9 * MAX_SLEW)  # 25 us at 2 kHz
STEP = round(ACQUIRE_S / TAU) + 5  # a step past the run's first ACQUIRE_S, when the slew bound holds


class ListPort:
    """The drive's port with this period's accepted packets given: (kind, fields, arrival - stamp in ns)."""

    def __init__(self, packets):
        self._packets = packets

    def packets(self):
        for kind, fields, offset in self._packets:
            stamp = 100.0  # s, on the controller's clock
            yield C.Packet(kind, 1, 1, stamp, fields), ("127.0.0.1", 9), round(stamp * 1e9) + offset


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    key = read_key(new_key(tmp_path_factory.mktemp("key") / "drive.key"))
    drive = DriveServer(etzd.StewartPlatform.default(), key, log=lambda line: None)
    yield drive
    drive.close()


def take(server, packets, hold="zoh", state=C.DRIVE_RUNNING, offset=1_000_000, step=STEP):
    """The session after one period's intake of ``packets``, and the state and command it returned."""
    session = _Session(1, ("127.0.0.1", 9), TAU, 100, hold)
    session.stamp_offset, session.last_valid = offset, 0.0
    saved, server.port = server.port, ListPort(packets)
    try:
        state, command = server._take(session, state, step)
    finally:
        server.port = saved
    return session, state, command


UPDATE = (STEP, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)


def test_a_packet_a_little_ahead_sets_the_offset_to_its_own(server):
    # 10 us less than the offset so far: within the slew, taken whole (the least transit time seen)
    session, _, command = take(server, [(C.UPDATE, UPDATE, 1_000_000 - 10_000)])
    assert session.stamp_offset == 1_000_000 - 10_000
    assert command == UPDATE and session.last_valid > 0.0


def test_a_packet_stamped_a_second_ahead_moves_the_offset_by_the_slew_only(server):
    session, _, command = take(server, [(C.UPDATE, UPDATE, 1_000_000 - 1_000_000_000)])
    assert session.stamp_offset == 1_000_000 - SLEW_NS == 975_000
    assert command == UPDATE  # a packet of the key's holder: applied, only its clock reading is bounded


@pytest.mark.parametrize("step", [0, 1, round(ACQUIRE_S / TAU) - 1])
def test_in_the_runs_first_moments_the_offset_falls_to_the_least_at_once(server, step):
    # START read 18 ms late (the drive busy when it came): the first packets of the run correct it whole
    update = (step, *UPDATE[1:])
    session, _, command = take(server, [(C.UPDATE, update, 1_000_000 - 18_000_000)], step=step)
    assert session.stamp_offset == 1_000_000 - 18_000_000
    assert command == update
    session, _, _ = take(server, [(C.UPDATE, update, 1_000_000 - 18_000_000)], step=round(ACQUIRE_S / TAU))
    assert session.stamp_offset == 1_000_000 - SLEW_NS  # from ACQUIRE_S on, bounded


def test_the_least_of_a_period_counts_and_a_later_arrival_never_raises_it(server):
    packets = [(C.HEARTBEAT, (5,), 1_000_000 + 500_000), (C.UPDATE, UPDATE, 1_000_000 - 20_000),
               (C.HEARTBEAT, (5,), 1_000_000 - 5_000)]  # fmt: skip
    session, _, _ = take(server, packets)
    assert session.stamp_offset == 1_000_000 - 20_000


@pytest.mark.parametrize(
    ("hold", "state", "kind", "fields", "reason"),
    [
        ("zoh", C.DRIVE_SHUTDOWN, C.UPDATE, UPDATE, "state"),  # an update while ramping to rest
        ("zoh", C.DRIVE_RUNNING, C.FF_CHUNK, (0,) + (0.0,) * (C.FF_ROWS * 6), "state"),  # set-up mid-run
        # a correction whose decay ratio 1 - tau lambda would make it grow (lambda = 5000 / s)
        ("feedforward-decay", C.DRIVE_RUNNING, C.CORRECTION, (5,) + (0.0,) * 12 + (5000.0,), "value"),
    ],
)
def test_a_refused_packet_feeds_neither_the_watchdog_nor_the_offset(server, hold, state, kind, fields, reason):
    before = server.receiver.rejection_counts()[reason]
    session, _, command = take(server, [(kind, fields, 1_000_000 - 1_000_000_000)], hold=hold, state=state)
    assert command is None
    assert session.stamp_offset == 1_000_000 and session.last_valid == 0.0
    assert server.receiver.rejection_counts()[reason] == before + 1
