"""The two processes end to end over 127.0.0.1: etzd serve and etzd control, the watchdog, kill -9,
and the fuzz of bad packets with a flood.  Every process a test starts is killed by it; every wait
is bounded.  Timing figures are the benchmark's (benchmarks/bench_realtime.py), not asserted here."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import etzd
from etzd.realtime import RealtimeError, UdpHexapod, read_key, run_realtime
from etzd.realtime._fuzz import BAD_KINDS, FuzzingHexapod
from etzd.realtime._procs import drive_process, read_line, session_summary
from etzd.realtime.keys import new_key

PLATFORM = etzd.StewartPlatform.default()
CONTROL_TIMEOUT = 180  # s: a bound on a whole etzd control run (start-up included) on a loaded machine
# ms: long enough that a loaded test machine's stalls do not trip it (the benchmark runs the default 50)
WATCHDOG = "500"


@pytest.fixture
def key_file(tmp_path):
    return new_key(tmp_path / "drive.key")


def _control(port: int, key_file, *args: str) -> list[str]:
    return [sys.executable, "-m", "etzd", "control", "--connect", f"127.0.0.1:{port}", "--key", str(key_file), *args]


def test_serve_and_control_end_to_end(key_file, tmp_path):
    out = tmp_path / "run"
    with drive_process(key_file, "--sessions", "1", "--watchdog", WATCHDOG) as (server, port):
        done = subprocess.run(
            _control(port, key_file, "--task", "rhomboid", "--controller", "zd", "--actuator", "feedforward",
                     "--duration", "0.5", "--out", str(out), "--json"),  # fmt: skip
            capture_output=True, text=True, timeout=CONTROL_TIMEOUT,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        summary = session_summary(server, 30)
    report = json.loads(done.stdout)
    assert report["timing"]["drive"]["updates_received"] == 1000
    timing = report["timing"]
    assert report["update_count"] == 1000 == timing["packets_sent"] == timing["drive"]["updates_received"]
    assert summary["updates_received"] == 1000 and summary["end"] == "stop" and summary["legs_still"]
    assert sum(summary["rejected"].values()) == 0
    # the feed-forward hold plays the path on through a loaded machine's stalls (the zero-order hold's legs
    # would keep their velocity: millimetres to centimetres at a load of 16); ZD with it is ZD offline,
    # a few micrometres; a wrong sign or a lost loop diverges at 50/s and leaves the 0.16 m path
    assert report["MAPE"] < 1e-3
    for name in ("rhomboid_zd.csv", "rhomboid_zd.json", "rhomboid_zd_pose.png", "rhomboid_zd_errors.png",
                 "rhomboid_zd_timing.png", "rhomboid_zd_timing.csv"):  # fmt: skip
        assert (out / name).stat().st_size > 0, name
    saved = json.loads((out / "rhomboid_zd.json").read_text())
    assert saved["params"]["derived"]["hardware"] == "udp" and saved["params"]["plant"] == "legs"
    assert saved["config"]["plant"] == "legs" and "timing" in saved


@pytest.mark.parametrize(("hold", "update_bytes"), [("feedforward", 116), ("feedforward-mean", 172),
                                                   ("feedforward-decay", 172)])  # fmt: skip
def test_feedforward_upload_and_rare_updates(key_file, hold, update_bytes):
    with drive_process(key_file, "--sessions", "1", "--watchdog", WATCHDOG) as (server, port):
        hardware = etzd.realtime.UdpHexapod(("127.0.0.1", port), read_key(key_file))
        try:
            result = run_realtime(PLATFORM, "rhomboid", etzd.ThresholdZD(50, epsilon=2e-5), hardware,
                                  duration=0.5, actuator=hold)  # fmt: skip
        finally:
            hardware.close()
        summary = session_summary(server, 30)
    timing = result.timing.summary()
    assert 0 < result.update_count == timing["packets_sent"] == summary["updates_received"] < 1000
    assert timing["other_packets"] >= 1 + 63 + 1  # HELLO, the 1000 rows in 63 chunks, START (and heartbeats)
    assert sum(summary["rejected"].values()) == 0 and summary["end"] == "stop"
    # the drive played the uploaded path: a lost upload or a wrong sign leaves the 0.16 m path by far more
    assert result.metrics["MAPE"] < 1e-3
    # every byte accounted for: HELLO 84, the chunks 836 each, START, the heartbeats and STOP 68 each, the updates
    heartbeats = timing["other_packets"] - (1 + 63 + 1 + 1)
    assert timing["bytes_sent"] == 84 + 63 * 836 + 68 * (2 + heartbeats) + update_bytes * result.update_count


def test_a_correction_whose_decay_would_grow_is_refused(key_file):
    class Wrong(UdpHexapod):
        def write(self, k, command):
            if k == 10:  # lambda 1e4 /s: 1 - tau lambda = -4, a correction growing fivefold a period
                command = np.concatenate([command[:12], [1e4]])
            super().write(k, command)

    with drive_process(key_file, "--sessions", "1", "--watchdog", WATCHDOG) as (server, port):
        hardware = Wrong(("127.0.0.1", port), read_key(key_file))
        try:
            result = run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), hardware, duration=0.1,
                                  actuator="feedforward-decay")  # fmt: skip
        finally:
            hardware.close()
        summary = session_summary(server, 30)
    assert hardware.packets_sent == 200 == result.update_count
    assert summary["updates_received"] == 199 and summary["rejected"]["value"] == 1
    assert result.metrics["MAPE"] < 1e-3  # the drive played the path on: the growing correction never applied


def test_kill_9_of_the_controller_trips_the_watchdog(key_file):
    with drive_process(key_file, "--sessions", "1", "--watchdog", WATCHDOG) as (server, port):
        control = subprocess.Popen(
            _control(port, key_file, "--task", "ellipse", "--controller", "zd", "--lambda", "100", "--duration", "8"),
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            read_line(server, 120, "session ")
            time.sleep(1.0)
            control.send_signal(signal.SIGKILL)
            control.wait(timeout=10)
        finally:
            control.kill()
            control.wait(timeout=10)
        watchdog = read_line(server, 30, "watchdog at step")
        summary = session_summary(server, 30)
    assert control.returncode == -signal.SIGKILL  # it was running when killed: the watchdog came after
    assert "ms silent" in watchdog
    assert summary["end"] == "watchdog" and summary["legs_still"] and summary["within_stroke"]
    assert 0 < summary["steps"] < 16000


def test_kill_9_of_the_server_ends_the_controller_with_one_line(key_file, tmp_path):
    out = tmp_path / "run"
    with drive_process(key_file, "--sessions", "1", "--watchdog", WATCHDOG) as (server, port):
        control = subprocess.Popen(
            _control(port, key_file, "--task", "rhomboid", "--controller", "zd", "--duration", "8", "--out", str(out)),
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            read_line(server, 120, "session ")
            time.sleep(1.0)
            server.send_signal(signal.SIGKILL)
            stdout, stderr = control.communicate(timeout=CONTROL_TIMEOUT)
        finally:
            control.kill()
            control.wait(timeout=10)
    lines = stderr.strip().splitlines()
    assert control.returncode == 1 and len(lines) == 1, stderr
    assert lines[0].startswith("etzd: error: the run stopped at step ") and "samples kept" in lines[0]
    assert "not running" in lines[0] or "stopped answering" in lines[0]
    rows = np.genfromtxt(out / "rhomboid_zd.csv", delimiter=",", names=True)
    assert 0 < rows.size < 16000


def test_a_lead_longer_than_the_watchdog_keeps_the_session(key_file):
    # the drive is silent from its answer to START until t'_0: the controller counts its silence from t_0
    with drive_process(key_file, "--sessions", "1", "--watchdog", WATCHDOG) as (server, port):
        hardware = UdpHexapod(("127.0.0.1", port), read_key(key_file))
        try:
            result = run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), hardware, duration=0.25, lead=2.0)
        finally:
            hardware.close()
        summary = session_summary(server, 30)
    assert len(result) == 500 == result.update_count == summary["updates_received"]
    assert summary["end"] == "stop" and summary["legs_still"]


@pytest.mark.parametrize(
    ("number", "code", "word"), [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")]
)
def test_a_signal_mid_session_ramps_the_legs_to_rest_then_exits(key_file, number, code, word):
    with drive_process(key_file, "--watchdog", WATCHDOG) as (server, port):

        class Signalling(UdpHexapod):
            def start(self, t0):
                super().start(t0)
                threading.Timer(0.3, server.send_signal, (number,)).start()

        hardware = Signalling(("127.0.0.1", port), read_key(key_file))
        try:
            with pytest.raises(RealtimeError, match="it was shut down .* ramped the legs to rest") as info:
                run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), hardware, duration=8.0)
        finally:
            hardware.close()
        ramping = read_line(server, 30, "ramping the legs to rest")
        summary = session_summary(server, 30)
        server.wait(timeout=30)  # it serves on (no --sessions) but for the signal
        rest = server.stdout.read()
    assert server.returncode == code and rest.strip().splitlines() == [f"etzd serve: {word}"]
    assert f": {word} at step " in ramping
    assert summary["end"] == word and summary["legs_still"] and summary["within_stroke"]
    # the ramp of the watchdog: half its time, 250 ms = 500 periods, from the velocities held then
    assert summary["still_steps_after_stopping"] == 500
    assert 0 < len(info.value.result) < 16000
    # every update sent was applied until the signal, or refused as out of turn while ramping
    assert summary["updates_received"] + summary["rejected"]["state"] == hardware.packets_sent


def test_a_signal_while_idle_exits_at_once(key_file):
    with drive_process(key_file, "--watchdog", WATCHDOG) as (server, port):
        server.send_signal(signal.SIGTERM)
        server.wait(timeout=30)
        rest = server.stdout.read()
    assert server.returncode == 143 and rest.strip().splitlines() == ["etzd serve: terminated"]


def test_a_drive_with_another_platform_or_key_is_refused(key_file, tmp_path):
    other = new_key(tmp_path / "other.key")
    with drive_process(key_file, "--sessions", "1", "--watchdog", WATCHDOG) as (server, port):
        for key, message in ((other, "did not answer"), (key_file, "another platform")):
            platform = PLATFORM if key == other else etzd.StewartPlatform.symmetric(stroke=0.15)
            hardware = etzd.realtime.UdpHexapod(("127.0.0.1", port), read_key(key))
            try:
                with pytest.raises(etzd.realtime.HardwareError, match=message):
                    run_realtime(platform, "rhomboid", etzd.ZD(50), hardware, duration=0.05)
            finally:
                hardware.close()


def test_fuzz_and_flood_none_applied_every_one_counted(key_file):
    with drive_process(key_file, "--sessions", "1", "--watchdog", WATCHDOG) as (server, port):
        flood = subprocess.Popen(
            [sys.executable, "-c", f"from etzd.realtime._flood import flood_main; flood_main('127.0.0.1', {port}, "
             "1e5, 100_000, 1.0)"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        )  # fmt: skip

        def go():
            flood.stdin.write("go\n")
            flood.stdin.flush()

        hardware = FuzzingHexapod(("127.0.0.1", port), read_key(key_file), on_start=go)
        try:
            read_line(flood, 60, "ready")
            result = run_realtime(PLATFORM, "rhomboid", etzd.ETZD(50, 15), hardware, duration=3.0)
            flooded = int(flood.communicate(timeout=60)[0].split()[0])
        finally:
            hardware.close()
            flood.kill()
            flood.wait(timeout=10)
        summary = session_summary(server, 30)
    assert len(BAD_KINDS) >= 20 and hardware.bad_sent >= 6000
    assert set(hardware.expected) == {reason for _, reason in BAD_KINDS}
    assert result.update_count == hardware.packets_sent == summary["updates_received"]  # no bad one applied
    expected = dict(hardware.expected)
    expected["sender"] = flooded  # the flood comes from another socket
    assert {k: v for k, v in summary["rejected"].items() if v} == expected
    assert flooded > 10_000 and summary["end"] == "stop"
