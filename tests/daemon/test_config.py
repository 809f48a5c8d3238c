"""Daemon settings: defaults, the YAML file, flags over the file, and clear errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from quicknav_mav.daemon.backoff import Backoff
from quicknav_mav.daemon.config import (
    FENCE_POLICIES,
    FENCE_RULES,
    DaemonSettings,
    fence_required,
    full_poll_interval_s,
    load_settings,
    read_config_file,
)
from quicknav_mav.errors import ConfigError

REPO = Path(__file__).resolve().parents[2]


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "daemon.yaml"
    path.write_text(text)
    return path


def test_defaults() -> None:
    s = load_settings({"connect": "udpin:0.0.0.0:14550", "obstacles": ["o.yaml"]})
    assert s == DaemonSettings(connect="udpin:0.0.0.0:14550", obstacles=("o.yaml",))
    # altitude unset: 10 m above home, guarded by max_descent (rewriting.altitude_choice)
    assert (s.compid, s.sysid, s.planner, s.altitude, s.poll_interval) == (191, 1, "quicknav", None, 5.0)
    assert s.max_descent == 10.0


def test_the_file_replaces_every_flag_and_paths_are_relative_to_it(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "connect: serial:/dev/ttyAMA0:921600\nobstacles: [a.yaml, sub/b.yaml]\nobstacles-from-fence: true\n"
        "planner: shortest\naltitude: 15\nclearance: 2.5\npoll_interval: 3\nallow_armed: true\nonce: true\n"
        "dry_run: true\nsysid: 2\ncompid: 195\nsigning_key: keys/fleet.key\nrequire_signing: true\n"
        "signing_state: state/ts\nlink_id: 3\nbusy_poll: 0\n",
    )
    s = load_settings({}, config_path=path)
    assert s.connect == "serial:/dev/ttyAMA0:921600"
    assert s.obstacles == (str(tmp_path / "a.yaml"), str(tmp_path / "sub/b.yaml"))
    assert s.obstacles_from_fence and s.allow_armed and s.once and s.dry_run and s.require_signing
    assert (s.planner, s.altitude, s.clearance, s.poll_interval) == ("shortest", 15.0, 2.5, 3.0)
    assert (s.sysid, s.compid, s.link_id, s.busy_poll) == (2, 195, 3, 0.0)
    assert s.signing_key == str(tmp_path / "keys/fleet.key")
    assert s.signing_state == str(tmp_path / "state/ts")


def test_flags_override_the_file(tmp_path: Path) -> None:
    path = write(
        tmp_path, "connect: udpin:0.0.0.0:14550\nobstacles: a.yaml\npoll_interval: 9\nplanner: shortest\n"
    )
    s = load_settings(
        {"poll_interval": 1.5, "planner": None, "connect": "udpout:10.0.0.1:14550"}, config_path=path
    )
    assert s.poll_interval == 1.5 and s.planner == "shortest" and s.connect == "udpout:10.0.0.1:14550"


def test_the_full_poll_is_every_third_poll_unless_set(tmp_path: Path) -> None:
    base = {"connect": "udpin:0.0.0.0:14550", "obstacles": ["a.yaml"]}
    assert full_poll_interval_s(load_settings(base)) == 15.0  # the default 5 s poll
    assert full_poll_interval_s(load_settings({**base, "poll_interval": 0.5})) == 1.5
    path = write(tmp_path, "connect: udpin:0.0.0.0:14550\nobstacles: a.yaml\nfull_poll_interval: 40\n")
    assert full_poll_interval_s(load_settings({}, config_path=path)) == 40.0
    with pytest.raises(ConfigError, match="full_poll_interval"):
        load_settings({**base, "full_poll_interval": 0.0})


def test_unknown_key_is_an_error_naming_the_key_and_file(tmp_path: Path) -> None:
    path = write(tmp_path, "connect: udpin:0.0.0.0:14550\npoll_intervall: 3\n")
    with pytest.raises(ConfigError) as info:
        load_settings({}, config_path=path)
    assert "poll_intervall" in str(info.value) and str(path) in str(info.value)


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("poll_interval: -1", "poll_interval"),
        ("poll_interval: fast", "poll_interval"),
        ("compid: 300", "compid"),
        ("sysid: true", "sysid"),
        ("planner: astar", "planner"),
        ("altitude: high", "altitude"),
        ("once: yes please", "once"),
        ("clearance: -2", "clearance"),
        ("busy_poll: -0.001", "busy_poll"),
        ("busy_poll: often", "busy_poll"),
        ("flavour: inav", "flavour"),
        ("obstacles: {a: 1}", "obstacles"),
        ("block_class: FORBIDDEN", "block_class"),
        ("block_class: [PROHIBITED, 3]", "block_class"),
        ("block_class: {a: 1}", "block_class"),
    ],
)
def test_bad_values_name_the_key(tmp_path: Path, text: str, key: str) -> None:
    path = write(tmp_path, f"connect: udpin:0.0.0.0:14550\nobstacles: a.yaml\n{text}\n")
    with pytest.raises(ConfigError) as info:
        load_settings({}, config_path=path)
    assert info.value.field == key and str(path) in str(info.value)


def test_bad_yaml_names_the_line(tmp_path: Path) -> None:
    path = write(tmp_path, "connect: udpin:0.0.0.0:14550\nobstacles: [a.yaml\n")
    with pytest.raises(ConfigError) as info:
        read_config_file(path)
    assert info.value.line is not None


def test_missing_connect_obstacles_and_conflicting_signing() -> None:
    with pytest.raises(ConfigError, match="--connect"):
        load_settings({"obstacles": ["a"]})
    with pytest.raises(ConfigError, match="obstacles"):
        load_settings({"connect": "udpin:0.0.0.0:1"})
    assert load_settings({"connect": "udpin:0.0.0.0:1", "obstacles_from_fence": True}).obstacles == ()
    with pytest.raises(ConfigError, match="not both"):
        load_settings(
            {"connect": "u", "obstacles": ["a"], "signing_key": "k", "signing_passphrase_file": "p"}
        )
    with pytest.raises(ConfigError, match="require_signing"):
        load_settings({"connect": "u", "obstacles": ["a"], "require_signing": True})


def test_the_example_config_in_deploy_loads() -> None:
    s = load_settings({}, config_path=REPO / "deploy" / "daemon.yaml")
    assert s.connect.startswith("serial:") and s.compid == 191 and s.obstacles


def test_empty_file_and_non_mapping(tmp_path: Path) -> None:
    assert read_config_file(write(tmp_path, "")) == {}
    with pytest.raises(ConfigError, match="mapping"):
        read_config_file(write(tmp_path, "- a\n- b\n"))
    with pytest.raises(ConfigError, match="cannot read"):
        read_config_file(tmp_path / "absent.yaml")


def test_backoff_doubles_up_to_the_cap_and_resets() -> None:
    b = Backoff(initial_s=1.0, max_s=5.0)
    assert b.ready(0.0)
    delays = []
    now = 100.0
    for _ in range(6):
        until = b.failed(now)
        delays.append(until - now)
        assert not b.ready(now) and b.ready(until)
        now = until
    assert delays == [1.0, 2.0, 4.0, 5.0, 5.0, 5.0]
    b.succeeded()
    assert b.delay_s() == 1.0 and b.ready(0.0)
    with pytest.raises(ValueError):
        Backoff(initial_s=0.0)


def test_the_example_systemd_unit_runs_the_daemon_with_restart_and_hardening() -> None:
    unit = (REPO / "deploy" / "quicknav-mav.service").read_text()
    lines = {
        line.split("=", 1)[0]: line.split("=", 1)[1]
        for line in unit.splitlines()
        if "=" in line and not line.startswith("#")
    }
    assert "daemon --config /etc/quicknav-mav/daemon.yaml" in lines["ExecStart"]
    assert lines["Restart"] == "on-failure" and lines["KillSignal"] == "SIGTERM"
    assert lines["NoNewPrivileges"] == "yes" and lines["ProtectSystem"] == "strict"
    assert lines["StateDirectory"] == "quicknav-mav"


def test_fence_settings_take_converts_choices_and_unset_means_not_asked_for(tmp_path: Path) -> None:
    from quicknav_mav import rewrite

    assert set(FENCE_POLICIES) == set(rewrite.FENCE_POLICIES) and set(FENCE_RULES) == set(rewrite.FENCE_RULES)
    base = {"connect": "udpin:0.0.0.0:14550", "obstacles": ["o.yaml"]}
    unset = load_settings(base)
    assert (unset.fence_policy, unset.fence_rule, fence_required(unset)) == (None, None, False)
    path = write(
        tmp_path, "connect: udpin:0.0.0.0:14550\nobstacles: o.yaml\nfence_policy: strict\nfence-rule: any\n"
    )
    given = load_settings({}, config_path=path)
    assert (given.fence_policy, given.fence_rule, fence_required(given)) == ("strict", "any", True)
    assert fence_required(load_settings({**base, "fence_rule": "auto"}))
    assert fence_required(load_settings({**base, "obstacles_from_fence": True}))
    with pytest.raises(
        ConfigError, match=r"fence_policy 'none': choose one of error, warn, strict"
    ) as caught:
        load_settings({}, config_path=write(tmp_path, "connect: x\nobstacles: o.yaml\nfence_policy: none\n"))
    assert caught.value.field == "fence_policy" and caught.value.path == str(tmp_path / "daemon.yaml")
    with pytest.raises(
        ConfigError, match=r"fence_policy false \(YAML reads off, no, on and yes as booleans\)"
    ):
        load_settings({}, config_path=write(tmp_path, "connect: x\nobstacles: o.yaml\nfence_policy: off\n"))


def test_block_class_takes_a_name_or_a_list_as_convert_does(tmp_path: Path) -> None:
    from quicknav_mav.mission.obstacles import DEFAULT_BLOCK, Restriction, block_classes

    base = "connect: udpin:0.0.0.0:14550\nobstacles: a.yaml\n"
    assert block_classes(load_settings({}, config_path=write(tmp_path, base)).block_class) == DEFAULT_BLOCK
    one = load_settings({}, config_path=write(tmp_path, base + "block_class: req_authorization\n"))
    assert block_classes(one.block_class) == {Restriction.REQ_AUTHORISATION}  # ED-318's spelling too
    every = load_settings({"block_class": ["all"]}, config_path=write(tmp_path, base + "block_class: [PROHIBITED]\n"))
    assert block_classes(every.block_class) == frozenset(Restriction)  # the flag wins


def test_the_daemon_and_rewrite_take_block_class_as_convert_does() -> None:
    from quicknav_mav.cli import build_parser
    from quicknav_mav.cli.daemon_cmd import settings_from_args

    parser = build_parser()
    args = parser.parse_args(["daemon", "--connect", "udpin:0.0.0.0:14550", "--obstacles", "a.yaml",
                              "--block-class", "CONDITIONAL", "--block-class", "PROHIBITED"])  # fmt: skip
    assert settings_from_args(args).block_class == ("CONDITIONAL", "PROHIBITED")
    with pytest.raises(SystemExit):
        parser.parse_args(["rewrite", "--connect", "udp:127.0.0.1:1", "--block-class", "FORBIDDEN"])
