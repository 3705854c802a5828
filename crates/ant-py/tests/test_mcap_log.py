"""An `antcov sim --log` file read as a Foxglove user's tooling reads it: PyPI's mcap with the
protobuf decoder for Foxglove's schemas and plain JSON for antcov's own topics."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

import antcov


def test_a_log_decodes_with_the_foxglove_schemas_and_embeds_the_scenario(cli: Path, tmp_path: Path) -> None:
    log = tmp_path / "run.mcap"
    subprocess.run(
        [
            str(cli),
            "sim",
            "arena-2x2.5",
            "--robots",
            "2",
            "--duration",
            "30",
            "--set",
            'faults=[{kind = "kidnap", robot = 0, at = {time = 10}}]',
            "--log",
            str(log),
        ],
        check=True,
        capture_output=True,
    )
    with log.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None
        topics = {c.topic: c for c in summary.channels.values()}
        assert {"/scene", "/tf", "/trail", "/coverage", "/robots/readings", "/events", "/antcov/events"} <= set(topics)
        schemas = {topics[t].schema_id: summary.schemas[topics[t].schema_id].name for t in ("/tf", "/scene", "/trail")}
        assert set(schemas.values()) == {"foxglove.FrameTransforms", "foxglove.SceneUpdate", "foxglove.Grid"}
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["antcov.end"]["steps"] == "900"
        scenario = antcov.Scenario.from_json(meta["antcov.run"]["scenario"])
        assert scenario.to_json() == antcov.Scenario.from_json(scenario.to_json()).to_json()

        last = -1
        frames = 0
        for _schema, channel, message, decoded in reader.iter_decoded_messages(topics=["/tf", "/scene"]):
            assert message.log_time >= last
            last = message.log_time
            if channel.topic == "/tf":
                frames += 1
                assert [t.child_frame_id for t in decoded.transforms] == ["robot_0", "robot_1"]
                for t in decoded.transforms:
                    assert 0.0 < t.translation.x < 2.0 and 0.0 < t.translation.y < 2.5
            else:
                ids = [e.id for e in decoded.entities]
                assert ids[0] == "walls" and "robot_1" in ids
                assert len(decoded.entities[0].lines[0].points) % 2 == 0
        assert frames == 61  # 2 Hz over 30 s, from time 0

    with log.open("rb") as f:
        reader = make_reader(f)
        readings = [json.loads(m.data) for _s, _c, m in reader.iter_messages(topics=["/robots/readings"])]
        events = [json.loads(m.data) for _s, _c, m in reader.iter_messages(topics=["/antcov/events"])]
    assert [e["kind"] for e in events] == ["fault"]
    assert events[0]["effect"]["effect"] == "kidnapped" and events[0]["step"] == 300
    # The scenario the CLI wrote rebuilds the run here: the same fault at the same step.
    rerun = antcov.Simulation(scenario)
    rerun.run(until=30.0)
    assert rerun.steps == 900
    assert [{k: e[k] for k in ("step", "kind", "effect")} for e in rerun.events()] == [
        {k: e[k] for k in ("step", "kind", "effect")} for e in events
    ]
    # One message per control tick (5 Hz over 30 s), each holding both robots.
    assert len(readings) == 150
    assert all([r["robot"] for r in tick["robots"]] == [0, 1] for tick in readings)
    r = readings[-1]["robots"][-1]
    assert len(r["ir"]) == 6 and 0 <= r["left_trail"] <= 4 and isinstance(r["bump"], bool)
