//! JSON Schemas of the recorded messages: the twin's own (signals, summary) and the
//! Foxglove well-known ones (`foxglove.FrameTransforms`, `foxglove.SceneUpdate`), written
//! here from their published field lists so Foxglove recognises them by name.

use serde_json::{json, Value};
use twin::signals::{SignalKind, SAMPLE_COLUMNS, SIGNALS};

/// The schema of `/wec/signals`.
pub fn signals() -> Value {
    let mut props = serde_json::Map::new();
    for sig in &SIGNALS {
        let ty = match sig.kind {
            SignalKind::Discrete => "integer",
            SignalKind::Continuous => "number",
        };
        props.insert(
            sig.name.into(),
            json!({
                "type": ty,
                "description": format!("{} ({})", sig.description, sig.unit),
                "unit": sig.unit,
            }),
        );
    }
    json!({
        "title": super::SIGNALS_SCHEMA,
        "description": "One output sample of a wec-twin run: the columns of timeseries.csv, same names and units (SI; the unit is also the suffix of each name).",
        "type": "object",
        "properties": props,
        "required": SAMPLE_COLUMNS.as_slice(),
    })
}

/// The schema of `/wec/sensors`: `time_s` and the measured signals (`names`; any of the
/// table's continuous signals when empty), in their units.
pub fn sensors(names: &[&str]) -> Value {
    let mut props = serde_json::Map::new();
    props.insert(
        "time_s".into(),
        json!({"type": "number", "description": "time of the reading (s)", "unit": "s"}),
    );
    for sig in SIGNALS
        .iter()
        .filter(|s| s.kind == SignalKind::Continuous)
        .filter(|s| names.is_empty() || names.contains(&s.name))
    {
        props.insert(
            sig.name.into(),
            json!({
                "type": "number",
                "description": format!("measured {} ({}): the signal plus its sensor's noise", sig.description, sig.unit),
                "unit": sig.unit,
            }),
        );
    }
    let mut required = vec!["time_s"];
    required.extend(names.iter().copied());
    json!({
        "title": super::SENSORS_SCHEMA,
        "description": "A reading of the rig's sensors ([sensors] of the scenario): the measured signals with their noise, named as the signal table; the true values are on /wec/signals.",
        "type": "object",
        "properties": props,
        "required": required,
    })
}

/// The schema of `/wec/summary`: the document summary.json holds, less the wall time.
pub fn summary() -> Value {
    json!({
        "title": super::SUMMARY_SCHEMA,
        "description": "The summary of a wec-twin run (as summary.json, without wall_time_s): energies, efficiencies, amplitudes, the energy audit, provenance. `complete` is false for an interrupted run.",
        "type": "object",
        "properties": {
            "model": { "type": "string" },
            "complete": { "type": "boolean" },
            "sim_time_s": { "type": "number" },
            "generated_energy_j": { "type": "number" },
            "mean_generated_power_w": { "type": "number" },
            "energy_audit": { "type": ["object", "null"] },
        },
        "required": ["model", "complete", "sim_time_s"],
    })
}

/// `wec.Change`: a timed change as it was applied (`/wec/events`).
pub fn change() -> Value {
    json!({
        "title": super::CHANGE_SCHEMA,
        "description": "A change of the running scenario (a [[changes]] table of the scenario, or a parameter set from Foxglove), at the start of the step it acted at: `set` holds the scenario keys and their values as --set takes them.",
        "type": "object",
        "properties": {
            "timestamp": time("simulation time of the step the change acted at"),
            "at_s": { "type": "number", "description": "the same time, s" },
            "origin": { "type": "string", "enum": ["scenario", "live"] },
            "set": { "type": "object" },
        },
        "required": ["timestamp", "at_s", "origin", "set"],
    })
}

fn time(description: &str) -> Value {
    json!({
        "type": "object",
        "title": "time",
        "properties": {
            "sec": { "type": "integer", "minimum": 0 },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
        },
        "description": description,
    })
}

fn duration(description: &str) -> Value {
    json!({
        "type": "object",
        "title": "duration",
        "properties": {
            "sec": { "type": "integer" },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
        },
        "description": description,
    })
}

fn xyz(title: &str, description: &str) -> Value {
    json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": {
            "x": { "type": "number" },
            "y": { "type": "number" },
            "z": { "type": "number" },
        },
        "required": ["x", "y", "z"],
    })
}

fn quaternion(description: &str) -> Value {
    json!({
        "title": "foxglove.Quaternion",
        "description": description,
        "type": "object",
        "properties": {
            "x": { "type": "number" },
            "y": { "type": "number" },
            "z": { "type": "number" },
            "w": { "type": "number" },
        },
        "required": ["x", "y", "z", "w"],
    })
}

fn pose() -> Value {
    json!({
        "title": "foxglove.Pose",
        "description": "Position and orientation of the primitive in the entity's frame",
        "type": "object",
        "properties": {
            "position": xyz("foxglove.Vector3", "Position"),
            "orientation": quaternion("Orientation"),
        },
        "required": ["position", "orientation"],
    })
}

fn color() -> Value {
    json!({
        "title": "foxglove.Color",
        "description": "RGBA colour, components in 0..1",
        "type": "object",
        "properties": {
            "r": { "type": "number" },
            "g": { "type": "number" },
            "b": { "type": "number" },
            "a": { "type": "number" },
        },
        "required": ["r", "g", "b", "a"],
    })
}

fn array(items: Value, description: &str) -> Value {
    json!({ "type": "array", "items": items, "description": description })
}

fn object(title: &str, properties: Value) -> Value {
    let required: Vec<String> = properties
        .as_object()
        .map(|m| m.keys().cloned().collect())
        .unwrap_or_default();
    json!({ "title": title, "type": "object", "properties": properties, "required": required })
}

/// `foxglove.FrameTransforms`.
pub fn frame_transforms() -> Value {
    let transform = object(
        "foxglove.FrameTransform",
        json!({
            "timestamp": time("Timestamp of transform"),
            "parent_frame_id": { "type": "string", "description": "Name of the parent frame" },
            "child_frame_id": { "type": "string", "description": "Name of the child frame" },
            "translation": xyz("foxglove.Vector3", "Position of the child frame's origin in the parent frame"),
            "rotation": quaternion("Orientation of the child frame in the parent frame"),
        }),
    );
    let mut v = object(
        super::FRAME_TRANSFORMS_SCHEMA,
        json!({ "transforms": array(transform, "Array of transforms") }),
    );
    v["description"] = json!("An array of FrameTransform messages");
    v
}

/// `foxglove.SceneUpdate`.
pub fn scene_update() -> Value {
    let points = array(xyz("foxglove.Point3", "Point"), "Points");
    let colors = array(color(), "Per-vertex colours (empty: use `color`)");
    let indices = array(
        json!({ "type": "integer", "minimum": 0 }),
        "Indices into `points`",
    );
    let arrow = object(
        "foxglove.ArrowPrimitive",
        json!({
            "pose": pose(),
            "shaft_length": { "type": "number" },
            "shaft_diameter": { "type": "number" },
            "head_length": { "type": "number" },
            "head_diameter": { "type": "number" },
            "color": color(),
        }),
    );
    let sized = |title: &str| {
        object(
            title,
            json!({ "pose": pose(), "size": xyz("foxglove.Vector3", "Size along each axis"), "color": color() }),
        )
    };
    let cylinder = object(
        "foxglove.CylinderPrimitive",
        json!({
            "pose": pose(),
            "size": xyz("foxglove.Vector3", "Size of the bounding box"),
            "bottom_scale": { "type": "number" },
            "top_scale": { "type": "number" },
            "color": color(),
        }),
    );
    let line = object(
        "foxglove.LinePrimitive",
        json!({
            "type": {
                "title": "foxglove.LineType",
                "description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST",
                "oneOf": [
                    { "title": "LINE_STRIP", "const": 0 },
                    { "title": "LINE_LOOP", "const": 1 },
                    { "title": "LINE_LIST", "const": 2 },
                ],
            },
            "pose": pose(),
            "thickness": { "type": "number" },
            "scale_invariant": { "type": "boolean" },
            "points": points.clone(),
            "color": color(),
            "colors": colors.clone(),
            "indices": indices.clone(),
        }),
    );
    let triangles = object(
        "foxglove.TriangleListPrimitive",
        json!({
            "pose": pose(),
            "points": points,
            "color": color(),
            "colors": colors,
            "indices": indices,
        }),
    );
    let text = object(
        "foxglove.TextPrimitive",
        json!({
            "pose": pose(),
            "billboard": { "type": "boolean" },
            "font_size": { "type": "number" },
            "scale_invariant": { "type": "boolean" },
            "color": color(),
            "text": { "type": "string" },
        }),
    );
    let model = object(
        "foxglove.ModelPrimitive",
        json!({
            "pose": pose(),
            "scale": xyz("foxglove.Vector3", "Scale factor"),
            "color": color(),
            "override_color": { "type": "boolean" },
            "url": { "type": "string" },
            "media_type": { "type": "string" },
            "data": { "type": "string", "contentEncoding": "base64" },
        }),
    );
    let key_value = object(
        "foxglove.KeyValuePair",
        json!({ "key": { "type": "string" }, "value": { "type": "string" } }),
    );
    let entity = object(
        "foxglove.SceneEntity",
        json!({
            "timestamp": time("Timestamp of the entity"),
            "frame_id": { "type": "string", "description": "Frame of reference" },
            "id": { "type": "string", "description": "Identifier of the entity (a newer entity with the same id replaces it)" },
            "lifetime": duration("How long the entity is shown (0: until replaced or deleted)"),
            "frame_locked": { "type": "boolean", "description": "Whether the entity moves with its frame" },
            "metadata": array(key_value, "Additional user-provided metadata"),
            "arrows": array(arrow, "Arrows"),
            "cubes": array(sized("foxglove.CubePrimitive"), "Cubes"),
            "spheres": array(sized("foxglove.SpherePrimitive"), "Spheres"),
            "cylinders": array(cylinder, "Cylinders and cones"),
            "lines": array(line, "Lines"),
            "triangles": array(triangles, "Triangle lists"),
            "texts": array(text, "Texts"),
            "models": array(model, "Models"),
        }),
    );
    let deletion = object(
        "foxglove.SceneEntityDeletion",
        json!({
            "timestamp": time("Timestamp of the deletion"),
            "type": {
                "title": "foxglove.SceneEntityDeletionType",
                "oneOf": [
                    { "title": "MATCHING_ID", "const": 0 },
                    { "title": "ALL", "const": 1 },
                ],
            },
            "id": { "type": "string" },
        }),
    );
    let mut v = object(
        super::SCENE_UPDATE_SCHEMA,
        json!({
            "deletions": array(deletion, "Scene entities to delete"),
            "entities": array(entity, "Scene entities to add or replace"),
        }),
    );
    v["description"] = json!("An update to the entities of a scene");
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signals_schema_has_every_csv_column_with_its_type() {
        let v = signals();
        for sig in &SIGNALS {
            let p = &v["properties"][sig.name];
            let want = if sig.kind == SignalKind::Discrete {
                "integer"
            } else {
                "number"
            };
            assert_eq!(p["type"], want, "{}", sig.name);
            assert_eq!(p["unit"], sig.unit);
        }
        assert_eq!(
            v["required"].as_array().map(Vec::len),
            Some(SAMPLE_COLUMNS.len())
        );
    }

    #[test]
    fn foxglove_schemas_carry_their_well_known_titles() {
        assert_eq!(frame_transforms()["title"], "foxglove.FrameTransforms");
        assert_eq!(scene_update()["title"], "foxglove.SceneUpdate");
        let entity = &scene_update()["properties"]["entities"]["items"];
        assert_eq!(entity["required"].as_array().map(Vec::len), Some(14));
    }
}
