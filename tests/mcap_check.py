"""Independent check of a wec recording with the PyPI `mcap` reader.

Usage: python3 tests/mcap_check.py FILE.mcap [--truncated]

Reads every message, decodes it with its channel's JSON encoding, and checks what the
twin promises: every schema is JSON Schema and decodes, signals carry every timeseries
column, counts match the sample interval the metadata gives, log times never go back,
the transforms form one tree rooted at `world`, and the scene entities are well formed.
With --truncated the file is one a killed run left: it is read up to its last complete
chunk (the reader's end-of-file error there is expected). Prints one JSON line of counts.
"""

import json
import sys

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader

SIGNAL_COLUMNS = [
    "time_s", "wave_elevation_m", "buoy_position_m", "buoy_velocity_m_s",
    "flywheel_speed_rad_s", "input_speed_rad_s", "clutch_engaged", "brake_torque_n_m",
    "pto_force_n", "excitation_force_n", "radiation_force_n", "generated_power_w",
    "clutch_direction", "hydrostatic_force_n", "drag_force_n", "friction_force_n",
    "clutch_torque_n_m", "flywheel_angle_rad", "shaft_stuck", "heave_m", "surge_m",
    "generated_energy_j", "frame_tilt_rad", "pinion_up_angle_rad", "pinion_down_angle_rad",
    "drive_gear_up_angle_rad", "drive_gear_down_angle_rad", "output_angle_rad",
    "side_load_n", "guide_friction_force_n", "identified_frequency_rad_s", "desired_mass_kg",
    "supplementary_mass_kg", "hfw_piston_position_m", "hfw_motor_speed_rad_s",
    "hfw_fill_fraction", "hfw_pressure_a_pa", "hfw_pressure_b_pa", "hfw_locked", "control_energy_j",
    "csm_cylinder_force_n", "csm_force_n", "csm_set_point_n", "csm_node_pressure_pa",
    "csm_low_pressure_pa", "csm_command_fraction", "end_stop_force_n",
    "hfw_speed_rad_s", "hfw_pinion_angle_rad", "hfw_chamber_angle_rad",
    "bushing_lower_n", "bushing_upper_n", "load_coefficient_n_m_s_rad",
]
ENTITY_KEYS = {
    "timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows",
    "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models",
}


def fail(message):
    print(f"mcap_check: {message}", file=sys.stderr)
    sys.exit(1)


def check(path, truncated):
    counts = {}
    last_log = {}
    schemas = {}
    signals = []
    tf_children = None
    metadata = {}
    entity_ids = set()
    ended_early = None
    with open(path, "rb") as f:
        reader = NonSeekingReader(f) if truncated else make_reader(f)
        if not truncated:
            summary = reader.get_summary()
            if summary is None or not summary.chunk_indexes:
                fail("a finished file must have a summary section with chunk indexes")
            for ci in summary.chunk_indexes:
                if ci.compression != "zstd":
                    fail(f"chunk compression {ci.compression!r}, expected zstd")
            for m in reader.iter_metadata():
                metadata[m.name] = m.metadata
        try:
            # File order: a sort by log time would read the whole file before yielding.
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                topic = channel.topic
                if schema is None or schema.encoding != "jsonschema":
                    fail(f"{topic}: schema encoding is not jsonschema")
                if channel.message_encoding != "json":
                    fail(f"{topic}: message encoding {channel.message_encoding!r}")
                if schema.id not in schemas:
                    schemas[schema.id] = json.loads(schema.data)
                    if schemas[schema.id].get("title") != schema.name:
                        fail(f"schema {schema.name}: title {schemas[schema.id].get('title')!r}")
                body = json.loads(message.data)
                counts[topic] = counts.get(topic, 0) + 1
                if message.log_time < last_log.get(topic, 0):
                    fail(f"{topic}: log time goes back at message {counts[topic]}")
                if message.publish_time != message.log_time:
                    fail(f"{topic}: publish time differs from log time")
                last_log[topic] = message.log_time
                if topic == "/wec/signals":
                    if list(body.keys()) != SIGNAL_COLUMNS:
                        fail(f"/wec/signals keys {list(body.keys())}")
                    if abs(body["time_s"] * 1e9 - message.log_time) > 1.0:
                        fail("/wec/signals: time_s differs from the log time")
                    signals.append(body["time_s"])
                elif topic == "/tf":
                    pairs = [(t["parent_frame_id"], t["child_frame_id"]) for t in body["transforms"]]
                    for t in body["transforms"]:
                        q = t["rotation"]
                        n = sum(q[k] ** 2 for k in "xyzw")
                        if abs(n - 1.0) > 1e-6:
                            fail(f"/tf: {t['child_frame_id']} rotation not unit ({n})")
                        stamp = t["timestamp"]["sec"] * 1_000_000_000 + t["timestamp"]["nsec"]
                        if stamp != message.log_time:
                            fail("/tf: transform timestamp differs from the log time")
                    children = [c for _, c in pairs]
                    if len(set(children)) != len(children):
                        fail("/tf: a frame has two parents")
                    parent = dict((c, p) for p, c in pairs)
                    for c in children:
                        seen = set()
                        node = c
                        while node != "world":
                            if node in seen or node not in parent:
                                fail(f"/tf: {c} does not lead to world")
                            seen.add(node)
                            node = parent[node]
                    if tf_children is None:
                        tf_children = sorted(children)
                    elif sorted(children) != tf_children:
                        fail("/tf: the set of frames changes")
                elif topic in ("/scene", "/scene/water"):
                    if set(body.keys()) != {"deletions", "entities"}:
                        fail(f"{topic}: keys {sorted(body.keys())}")
                    for e in body["entities"]:
                        if set(e.keys()) != ENTITY_KEYS:
                            fail(f"{topic}: entity keys {sorted(e.keys())}")
                        entity_ids.add(e["id"])
                        for tri in e["triangles"]:
                            n = len(tri["points"])
                            if not tri["indices"] or len(tri["indices"]) % 3:
                                fail(f"{topic}: {e['id']}: indices not in triangles")
                            if max(tri["indices"]) >= n:
                                fail(f"{topic}: {e['id']}: index out of range")
                elif topic == "/wec/summary":
                    if "complete" not in body or "wall_time_s" in body:
                        fail("/wec/summary: needs `complete` and no wall time")
        except McapError as e:
            if not truncated:
                raise
            ended_early = f"{type(e).__name__}: {e}"
        except EOFError as e:
            if not truncated:
                raise
            ended_early = f"EOFError: {e}"
    if not signals:
        fail("no /wec/signals messages")
    steps = [b - a for a, b in zip(signals, signals[1:])]
    if any(s <= 0 for s in steps):
        fail("/wec/signals: time is not increasing")
    if not truncated:
        interval = float(metadata["recording"]["output_interval_s"])
        expected = round((signals[-1] - signals[0]) / interval) + 1
        if counts["/wec/signals"] != expected:
            fail(f"/wec/signals: {counts['/wec/signals']} messages, expected {expected}")
        if counts.get("/tf") != counts["/wec/signals"] and interval >= 0.01:
            fail("/tf: one transform message per sample expected at this rate")
        if counts.get("/wec/summary") != 1 or counts.get("/scene") != 1:
            fail("one /wec/summary and one /scene message expected")
        for name in ["scenario", "wec", "hydro_database", "recording", "run_status"]:
            if name not in metadata:
                fail(f"metadata {name} missing")
    if tf_children is None or "buoy" not in tf_children:
        fail("no /tf with the buoy")
    print(json.dumps({
        "counts": counts,
        "first_s": signals[0],
        "last_s": signals[-1],
        "frames": tf_children,
        "entities": sorted(entity_ids),
        "ended_early": ended_early,
    }))


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args:
        fail("usage: mcap_check.py FILE.mcap [--truncated]")
    check(args[0], "--truncated" in args)
