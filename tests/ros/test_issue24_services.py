"""Issue 24 against live nodes: every DDS socket on 127.0.0.1; the manager's services trust no caller
(no file-content oracle, runs only under runs_root, bounded numbers, alive after any bad request); its
evolve child dies with it; a sim worker keeps answering after a hostile work item. Each failed before."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rosutil import ENDLESS_RUN_ARGS, alive, domain_id, ros_env, stop_nodes

pytestmark = pytest.mark.ros
CLI = (sys.executable, "-m", "neatnav.cli")


def _sockets(pids: set[int]) -> list[tuple[str, int, str]]:
    """(netid, Recv-Q, local address) of the UDP and TCP sockets (listening or bound) of `pids`."""
    out = subprocess.run(
        ["ss", "-H", "-a", "-n", "-p", "-u", "-t"], capture_output=True, text=True, check=True
    )
    found = []
    for line in out.stdout.splitlines():  # Netid State Recv-Q Send-Q Local:Port Peer:Port Process
        if any(f"pid={pid}," in line for pid in pids):
            fields = line.split()
            found.append((fields[0], int(fields[2]), fields[4]))
    return found


def _loopback(address: str) -> bool:
    return address.startswith(("127.0.0.1:", "[::1]:"))


def _wait_for_log(log: Path, text: str, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while text not in log.read_text(errors="replace"):
        assert time.monotonic() < deadline, log.read_text(errors="replace")
        time.sleep(0.2)


def test_nodes_receive_on_no_socket_beyond_loopback(tmp_path: Path) -> None:
    """LOCALHOST discovery (the project rule) plus neatnav's Fast DDS profile: every port a DDS peer sends
    to (the domain's RTPS ports) is bound to 127.0.0.1, and the few sockets rmw_fastrtps's LOCALHOST mode
    binds beyond it (0.0.0.0, the external address) are send-only: a datagram delivered there is never
    read. Without the profile the RTPS ports are bound to 0.0.0.0 (this failed before)."""
    import socket

    domain = domain_id()
    env = ros_env(domain)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"  # never SYSTEM_DEFAULT (project rule)
    log = tmp_path / "worker.log"
    worker = subprocess.Popen(
        [sys.executable, "-m", "evolution_manager.nodes.sim_worker_node"],
        env=env,
        stdout=log.open("wb"),
        stderr=subprocess.STDOUT,
    )
    try:
        _wait_for_log(log, "ready")
        time.sleep(1.0)  # discovery sockets are opened with the participant; give it a moment
        sockets = _sockets({worker.pid})
        beyond = [(net, address) for net, _, address in sockets if not _loopback(address)]
        for net, address in beyond:  # poke each one: DDS must leave the datagram unread
            assert net == "udp", f"a TCP socket beyond loopback: {address}"
            host, _, port = address.rpartition(":")
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as poke:
                poke.sendto(b"not rtps", ("127.0.0.1" if host in ("0.0.0.0", "*") else host, int(port)))
        time.sleep(1.0)
        unread = {address: queued for _, queued, address in _sockets({worker.pid})}
    finally:
        assert stop_nodes(worker) == [0]
    assert sockets, "the node opened no socket at all?"
    rtps = range(7400 + 250 * domain, 7400 + 250 * (domain + 1))  # RTPS ports of the domain (PB + DG*d)
    wide = [a for _, _, a in sockets if int(a.rpartition(":")[2]) in rtps and not _loopback(a)]
    assert not wide, f"RTPS ports bound beyond loopback: {wide}"
    read = [address for _, address in beyond if unread.get(address, 0) == 0]
    assert not read, f"sockets beyond loopback that DDS reads from: {read}"


def _manager(tmp_path: Path, domain: int, genome_root: Path) -> tuple[subprocess.Popen[bytes], Path]:
    log = tmp_path / "manager.log"
    args = [sys.executable, "-m", "evolution_manager.nodes.manager_node", "--ros-args"]
    args += ["-p", "workers:=1", "-p", f"genome_root:={genome_root}", "-p", f"runs_root:={tmp_path / 'runs'}"]
    return subprocess.Popen(args, env=ros_env(domain), stdout=log.open("wb"), stderr=subprocess.STDOUT), log


def test_manager_services_trust_no_caller(tmp_path: Path, genomes_dir: Path) -> None:
    import rclpy
    from rosutil import call

    from neatnav_interfaces.srv import Evaluate, RunStatus, StartRun

    domain = domain_id()
    secret = tmp_path / "secret.txt"
    secret.write_text("SECRET-FIRST-LINE\n")
    manager, log = _manager(tmp_path, domain, genomes_dir)
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("hostile_probe")
    try:
        evaluate = node.create_client(Evaluate, "/evolution_manager/evaluate")
        for genomes in ([str(secret)], ["/etc/passwd", "/etc/shadow"], ["../../../../etc/passwd"]):
            answer = call(node, evaluate, Evaluate.Request(genomes=genomes))
            assert not answer.success  # type: ignore[attr-defined]
            assert "SECRET" not in answer.message and "root:" not in answer.message  # type: ignore[attr-defined]
        good = str(genomes_dir / "bearing_neat_gru" / "g1")
        for limit in (float("inf"), 1e300, float("nan"), -1.0):
            answer = call(node, evaluate, Evaluate.Request(genomes=[good], time_limit_s=limit))
            assert not answer.success and "time_limit_s" in answer.message  # type: ignore[attr-defined]
        start = node.create_client(StartRun, "/evolution_manager/start_run")
        for run_dir, args in (("/tmp/elsewhere", []), ("../up", []), ("ok", ["--out", str(tmp_path / "x")])):
            answer = call(node, start, StartRun.Request(run_dir=run_dir, args=args))
            assert not answer.success and answer.pid == 0  # type: ignore[attr-defined]
        assert not (tmp_path / "x").exists() and not (tmp_path / "up").exists()
        status = call(
            node, node.create_client(RunStatus, "/evolution_manager/run_status"), RunStatus.Request()
        )
        assert not status.started  # type: ignore[attr-defined]  # still serving after every bad request
        answer = call(node, start, StartRun.Request(run_dir="camp/r1", args=ENDLESS_RUN_ARGS))
        assert answer.success, answer.message  # type: ignore[attr-defined]
        child = int(answer.pid)  # type: ignore[attr-defined]
        deadline = time.monotonic() + 120
        while not (tmp_path / "runs" / "camp" / "r1" / "generations.csv").exists():
            assert time.monotonic() < deadline and alive(child), log.read_text(errors="replace")
            time.sleep(0.2)
        os.kill(manager.pid, signal.SIGKILL)  # the node dies hard: its run must not live on
        manager.wait(timeout=10)
        deadline = time.monotonic() + 10
        while alive(child) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not alive(child), "the evolve child outlived its SIGKILLed manager"
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        stop_nodes(manager)


def test_a_hostile_work_item_gets_an_error_and_the_worker_answers_on(
    tmp_path: Path, genomes_dir: Path
) -> None:
    import rclpy
    from evolution_manager.evaluation.work import encode_work
    from evolution_manager.experiment.tasks import make_task
    from evolution_manager.ros.protocol import RESULT_TOPIC, WORK_TOPIC
    from evolution_manager.ros.qos import WORK_QOS
    from neatgru_controller.formats import load_genome
    from std_msgs.msg import String

    domain = domain_id()
    log = tmp_path / "worker.log"
    worker = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "evolution_manager.nodes.sim_worker_node",
            "--ros-args",
            "-p",
            "worker_name:=w1",
        ],
        env=ros_env(domain),
        stdout=log.open("wb"),
        stderr=subprocess.STDOUT,
    )
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("hostile_work")
    results: list[dict[str, object]] = []
    node.create_subscription(String, RESULT_TOPIC, lambda m: results.append(json.loads(m.data)), WORK_QOS)
    publisher = node.create_publisher(String, WORK_TOPIC, WORK_QOS)
    try:
        _wait_for_log(log, "ready")
        deadline = time.monotonic() + 30
        while publisher.get_subscription_count() == 0:
            assert time.monotonic() < deadline
            rclpy.spin_once(node, timeout_sec=0.1)
        task = make_task("bearing", seed=4, n_trials=1, time_limit_s=1.0)
        request = encode_work(task, 3, [load_genome(genomes_dir / "bearing_neat_gru" / "g1")])
        hostile = json.loads(json.dumps(request))
        hostile["options"]["time_limit_ticks"] = 1e300
        for text in ("[" * 100_000, '{"batch": "x", "worker": "w1", "request": {}}'):
            publisher.publish(String(data=text))  # garbage: ignored, the node lives on
        for batch, item in ((1, hostile), (2, request)):
            publisher.publish(String(data=json.dumps({"batch": batch, "worker": "w1", "request": item})))
        deadline = time.monotonic() + 120
        while len(results) < 2 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        codes = stop_nodes(worker)
    by_batch = {r["batch"]: r for r in results}
    assert by_batch[1]["ok"] is False and "time_limit_ticks" in str(by_batch[1]["error"]), results
    assert by_batch[2]["ok"] is True, results
    assert codes == [0], log.read_text(errors="replace")


def _write_bag(path: Path, topic: str, gap_ns: int) -> None:
    from evolution_manager.ros.bag import EpisodeRecorder
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    with EpisodeRecorder(path, metadata={"env_name": "demo"}) as bag:
        for i, at in enumerate((0, gap_ns, gap_ns + 1)):
            bag.write(topic, "std_msgs/msg/String", serialize_message(String(data=str(i))), at)


def _replay(path: Path, domain: int) -> subprocess.Popen[str]:
    command = [*CLI, "replay", str(path), "--publish", "--domain-id", str(domain)]
    return subprocess.Popen(
        command, env=ros_env(domain), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def test_replay_cuts_a_huge_gap_and_refuses_a_bad_topic(tmp_path: Path) -> None:
    domain = domain_id()
    gap = tmp_path / "gap.mcap"
    _write_bag(gap, "/bot0/status", gap_ns=10**18)  # 1e9 s between the first two messages
    started = time.monotonic()
    player = _replay(gap, domain)
    output = player.communicate(timeout=60)[0]  # nobody listens: 10 s of waiting, then the pauses, cut
    assert player.returncode == 0 and "published 3 messages" in output, output
    assert time.monotonic() - started < 40
    bad = tmp_path / "bad.mcap"
    _write_bag(bad, "/bad topic!", gap_ns=1)
    player = _replay(bad, domain)
    output = player.communicate(timeout=60)[0]
    assert player.returncode == 2 and "Traceback" not in output, output
    assert "not a valid ROS topic name" in output.strip().splitlines()[-1]


def test_replay_honours_sigterm_in_a_long_gap(tmp_path: Path) -> None:
    import rclpy
    from footbot_sim.nodes.common import SENSOR_QOS
    from std_msgs.msg import String

    domain = domain_id()
    path = tmp_path / "gap.mcap"
    _write_bag(path, "/bot0/status", gap_ns=10**12)  # 1000 s: cut to the bounded pause
    player = _replay(path, domain)
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("replay_listener")
    heard: list[str] = []
    node.create_subscription(String, "/bot0/status", lambda m: heard.append(m.data), SENSOR_QOS)
    try:
        deadline = time.monotonic() + 30
        while not heard and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        assert heard == ["0"]  # now pausing before the second message
        player.send_signal(signal.SIGTERM)
        output = player.communicate(timeout=10)[0]
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        if player.poll() is None:
            player.kill()
    assert player.returncode == 0 and "Traceback" not in output, output


def test_launch_record_exits_cleanly_on_sigterm(tmp_path: Path, kim209_dir: Path) -> None:
    domain = domain_id()
    bag = tmp_path / "ep.mcap"
    command = [*CLI, "launch", "--env", str(kim209_dir / "rand_env_2.png")]
    command += ["--controller", "ibug", "--record", str(bag), "--domain-id", str(domain), "--timeout", "300"]
    launcher = subprocess.Popen(
        command, env=ros_env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        deadline = time.monotonic() + 180
        while not (bag.exists() and bag.stat().st_size > 20_000):
            assert launcher.poll() is None and time.monotonic() < deadline, launcher.communicate()[1]
            time.sleep(0.2)
        children = [
            int(p)
            for p in subprocess.run(
                ["pgrep", "-P", str(launcher.pid)], capture_output=True, text=True
            ).stdout.split()
        ]
        launcher.send_signal(signal.SIGTERM)
        _, err = launcher.communicate(timeout=60)
    finally:
        if launcher.poll() is None:
            launcher.kill()
    assert "Traceback" not in err and "ExternalShutdownException" not in err, err
    assert launcher.returncode == 130 and "interrupted" in err, err
    assert children and not any(alive(pid) for pid in children)


def _foreign_simulator(tmp_path: Path, environment: Path, domain: int) -> subprocess.Popen[bytes]:
    """Another simulator on the same domain and robot name: another maze, real time, resetting itself."""
    params = ["environment:=" + str(environment), "lockstep:=false", "auto_reset:=true", "min_subscribers:=0"]
    args = [sys.executable, "-m", "footbot_sim.nodes.simulator_node", "--ros-args"]
    for param in params:
        args += ["-p", param]
    log = (tmp_path / "foreign.log").open("wb")
    return subprocess.Popen(args, env=ros_env(domain), stdout=log, stderr=subprocess.STDOUT)


def _launch(tmp_path: Path, environment: Path, domain: int, *more: str) -> subprocess.Popen[str]:
    command = [*CLI, "launch", "--env", str(environment), "--controller", "ibug", "--domain-id", str(domain)]
    command += ["--log-dir", str(tmp_path / "logs"), "--timeout", "120", *more]
    return subprocess.Popen(
        command, env=ros_env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _one_line_duplicate_error(launcher: subprocess.Popen[str], domain: int) -> tuple[str, str]:
    """(the error line, all of stderr) of a launch that refused a second simulator."""
    _, err = launcher.communicate(timeout=180)
    last = err.strip().splitlines()[-1] if err.strip() else ""
    assert launcher.returncode == 2, err
    assert "Traceback" not in err, err
    assert last.startswith("neatnav launch: error: another simulator "), err
    assert f"ROS_DOMAIN_ID={domain}" in last and "--domain-id" in last, last
    return last, err


def test_launch_refuses_a_second_simulator_on_its_domain(tmp_path: Path, kim209_dir: Path) -> None:
    """Before: launch reset and followed both simulators (ticks 2705 -> 183 -> 2138, the other one's time
    limit reported, never ending); now a one-line error naming the other node (usually before the reset,
    once discovery has settled; at the latest at the first check of the episode, 0.5 s in)."""
    domain = domain_id()
    foreign = _foreign_simulator(tmp_path, kim209_dir / "rand_env_3.png", domain)
    try:
        launcher = _launch(tmp_path, kim209_dir / "rand_env_2.png", domain)
        try:
            last, _ = _one_line_duplicate_error(launcher, domain)
        finally:
            if launcher.poll() is None:
                launcher.kill()
        assert foreign.poll() is None  # the other simulator is not ours to stop
    finally:
        stop_nodes(foreign)
    assert "/simulator" in last or "a node not yet named" in last, last
    children = [
        int(p)
        for p in subprocess.run(
            ["pgrep", "-P", str(launcher.pid)], capture_output=True, text=True
        ).stdout.split()
    ]
    assert not children  # launch stopped its own nodes


def test_launch_stops_when_a_second_simulator_joins_mid_episode(tmp_path: Path, kim209_dir: Path) -> None:
    """A simulator that appears while the episode runs (real time: a 300 s episode) ends it with the same
    one-line error within seconds instead of interleaving its ticks."""
    domain = domain_id()
    launcher = _launch(tmp_path, kim209_dir / "rand_env_2.png", domain, "--rate", "1")
    foreign = None
    try:
        assert launcher.stderr is not None
        deadline = time.monotonic() + 180
        while "tick" not in (line := launcher.stderr.readline()):  # the first progress line: running
            assert line and time.monotonic() < deadline, "launch ended before its episode ran"
        foreign = _foreign_simulator(tmp_path, kim209_dir / "rand_env_3.png", domain)
        started = time.monotonic()
        _one_line_duplicate_error(launcher, domain)
        assert time.monotonic() - started < 60
    finally:
        if launcher.poll() is None:
            launcher.kill()
        if foreign is not None:
            stop_nodes(foreign)


def test_an_ibug_mode_simulator_refuses_huge_wheel_speeds_and_keeps_serving(
    tmp_path: Path, kim209_dir: Path
) -> None:
    """Before: three `[1e6, 5e5]` on wheel_speeds_cm_s put the unclamped (I-Bug) simulator at 100 % CPU,
    deaf to its services and to SIGINT. Now each is refused in one logged line and the node runs on."""
    import rclpy
    from rosutil import call
    from std_msgs.msg import Float64MultiArray

    from neatnav_interfaces.srv import GetEpisodeStatus

    domain = domain_id()
    log = tmp_path / "sim.log"
    params = [
        f"environment:={kim209_dir / 'rand_env_2.png'}",
        "sensors:=ibug_24",
        "max_wheel_cm_s:=-1.0",  # as `neatnav launch --controller ibug` starts it: no wheel clamp
        "lockstep:=false",
        "min_subscribers:=0",
    ]
    args = [sys.executable, "-m", "footbot_sim.nodes.simulator_node", "--ros-args"]
    for param in params:
        args += ["-p", param]
    sim = subprocess.Popen(args, env=ros_env(domain), stdout=log.open("wb"), stderr=subprocess.STDOUT)
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("hostile_driver")
    try:
        status = node.create_client(GetEpisodeStatus, "/bot0/episode_status")
        before = call(node, status, GetEpisodeStatus.Request())
        wheels = node.create_publisher(Float64MultiArray, "/bot0/wheel_speeds_cm_s", 10)
        deadline = time.monotonic() + 30
        while wheels.get_subscription_count() < 1:
            assert time.monotonic() < deadline, "the simulator never subscribed to its wheel speeds"
            rclpy.spin_once(node, timeout_sec=0.05)
        for _ in range(3):
            wheels.publish(Float64MultiArray(data=[1e6, 5e5]))
            rclpy.spin_once(node, timeout_sec=0.1)
        _wait_for_log(log, "rejected message (3 so far)")
        after = call(node, status, GetEpisodeStatus.Request())  # still serving
        assert after.available and after.status.tick > before.status.tick  # type: ignore[attr-defined]
        assert all(abs(v) < 1e3 for v in (after.status.x, after.status.y))  # type: ignore[attr-defined]
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        codes = stop_nodes(sim)
    assert codes == [0], log.read_text(errors="replace")  # SIGINT still ends it
    assert "within ±1000 cm/s" in log.read_text(errors="replace")


def test_each_status_must_carry_this_episodes_environment_robot_and_episode() -> None:
    """The per-message tell: a status stamped by another simulator instance, or naming another
    environment or robot, or an episode after the one our reset started, is another simulator's
    (dropped, then a one-line error); an earlier episode is a stale one of ours (dropped silently); only
    ours becomes the latest status. The instance stamp tells apart two simulators on the same maze at
    the same episode number, which nothing else does."""
    import rclpy
    from evolution_manager.ros.episode_watcher import DuplicateNodeError, EpisodeWatcher

    rclpy.init(domain_id=domain_id())
    try:
        watcher = EpisodeWatcher("bot0", None, env_name="rand_env_2")
        watcher.episode = 3  # what the reset answered
        watcher.simulator = "/simulator@host:100"
        ours = {
            "env": "rand_env_2",
            "robot": "bot0",
            "episode": 3,
            "tick": 7,
            "done": False,
            "simulator": "/simulator@host:100",
        }
        assert watcher.take_status(ours) and watcher.status is ours
        assert not watcher.take_status({**ours, "episode": 2, "done": True})  # stale: ours, earlier
        assert watcher.foreign is None and watcher.status is ours
        watcher.check_alone()  # nothing else on this domain
        for theirs, named in (
            ({**ours, "env": "rand_env_3", "done": True}, "env 'rand_env_3'"),
            ({**ours, "robot": "bot1"}, "robot 'bot1'"),
            ({**ours, "episode": 40}, "episode 40 after ours (3)"),
            ({**ours, "simulator": "/simulator@host:200"}, "simulator '/simulator@host:200'"),
        ):
            watcher.foreign = None
            assert not watcher.take_status(theirs) and watcher.status is ours
            with pytest.raises(DuplicateNodeError, match="another simulator answers for /bot0/status") as err:
                watcher.check_alone()
            assert named in str(err.value) and "--domain-id" in str(err.value)
        watcher.destroy_node()
    finally:
        rclpy.try_shutdown()
