//! Saving a scene back to TOML, and reading the parameters of a saved solution.

use super::{Scene, SceneError};
use std::collections::BTreeMap;

/// Parameter values by name, per frame.
pub type FrameParams = BTreeMap<i64, BTreeMap<String, f64>>;

/// The per-frame parameters of a sequence's solutions (the array `mirage solve --frames
/// --json` prints: objects with `frame` and `params`); `None` where the JSON is one solution.
pub fn frame_params_from_json(text: &str, file: &str) -> Result<Option<FrameParams>, SceneError> {
    let Ok(serde_json::Value::Array(items)) = serde_json::from_str(text) else {
        return Ok(None);
    };
    let mut out = BTreeMap::new();
    for (i, item) in items.iter().enumerate() {
        let bad = |message: String| SceneError {
            file: file.to_string(),
            line: 0,
            column: 0,
            field: format!("[{i}].frame"),
            message,
        };
        let frame = item
            .get("frame")
            .and_then(|f| f.as_i64())
            .ok_or_else(|| bad("missing, or not a whole frame number".into()))?;
        let params = params_of(item, file, &format!("[{i}]."))?;
        if out.insert(frame, params).is_some() {
            return Err(bad(format!("frame {frame} is given twice")));
        }
    }
    Ok(Some(out))
}

/// The `params` object of a saved solution's JSON (what `mirage solve --json` writes): the
/// effective value of each parameter by name. Apply it with [`Scene::set_params`].
pub fn params_from_json(text: &str, file: &str) -> Result<BTreeMap<String, f64>, SceneError> {
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| SceneError {
        file: file.to_string(),
        line: e.line(),
        column: e.column(),
        field: "params".into(),
        message: format!("not valid JSON: {e}"),
    })?;
    params_of(&value, file, "")
}

/// The `params` object of one solution, `at` prefixing the fields errors name (`[3].` in a
/// sequence's array).
fn params_of(
    value: &serde_json::Value,
    file: &str,
    at: &str,
) -> Result<BTreeMap<String, f64>, SceneError> {
    let err = |field: String, message: String| SceneError {
        file: file.to_string(),
        line: 1,
        column: 1,
        field,
        message,
    };
    let params = value
        .get("params")
        .and_then(|p| p.as_object())
        .ok_or_else(|| {
            err(
                format!("{at}params"),
                "missing, or not an object of name → value".into(),
            )
        })?;
    params
        .iter()
        .map(|(k, v)| match v.as_f64() {
            Some(x) => Ok((k.clone(), x)),
            None => Err(err(
                format!("{at}params.{k}"),
                format!("{v} is not a number"),
            )),
        })
        .collect()
}

use crate::keys::Interpolation;
use crate::pairs::PointPair;

impl Scene {
    /// The scene as TOML with its current parameters (as `[atmosphere.params]`) and pairs
    /// (as `[[pairs]]`, with their keys); everything else, comments included, is kept as it was written.
    pub fn to_toml(&self) -> String {
        use toml_edit::{ArrayOfTables, DocumentMut, Item, Table, value};
        let mut doc: DocumentMut = self.source.parse().unwrap_or_default();
        let names = self.param_names();
        if let Some(atm) = doc.get_mut("atmosphere").and_then(Item::as_table_mut) {
            let params = atm
                .entry("params")
                .or_insert_with(|| Item::Table(Table::new()));
            if let Some(params) = params.as_table_mut() {
                // Names of another model (`model = "auto"` may have chosen one) go.
                params.retain(|k, _| names.iter().any(|n| n == k));
                for (name, v) in names.iter().zip(&self.params) {
                    set_keeping_comment(params, name, (*v).into());
                }
            }
        }
        let written: Option<&mut ArrayOfTables> =
            doc.get_mut("pairs").and_then(Item::as_array_of_tables_mut);
        let mut pairs = match written {
            // The same pairs as the file's: each table keeps its comments.
            Some(a) if a.len() == self.pairs.len() => std::mem::take(a),
            _ => ArrayOfTables::new(),
        };
        let fresh = pairs.is_empty();
        for (i, p) in self.pairs.iter().enumerate() {
            let mut t = Table::new();
            if let Some(n) = &p.name {
                t.insert("name", value(n.as_str()));
            }
            let arr = |x: &[f64]| value(toml_edit::Array::from_iter(x.iter().copied()));
            // A point given in plate pixels stays in pixels, so it follows the camera.
            match p.source_px {
                Some(px) => t.insert("source_px", arr(&px)),
                None => t.insert("source", arr(&p.pair.source)),
            };
            match p.destination_px {
                Some(px) => t.insert("destination_px", arr(&px)),
                None => t.insert("destination", arr(&p.pair.destination)),
            };
            if let Some(track) = self.motion.pairs.get(i).filter(|t| !t.keys.is_empty()) {
                if track.interpolation == Interpolation::Smooth {
                    t.insert("interpolation", value("smooth"));
                }
                let mut keys = ArrayOfTables::new();
                for (frame, v) in &track.keys {
                    let key = PointPair::unpacked(v);
                    let mut k = Table::new();
                    k.insert("frame", value(*frame));
                    k.insert("source", arr(&key.source));
                    k.insert("destination", arr(&key.destination));
                    keys.push(k);
                }
                t.insert("keys", Item::ArrayOfTables(keys));
            }
            match pairs.get_mut(i).filter(|_| !fresh) {
                Some(old) => {
                    old.retain(|k, _| t.contains_key(k));
                    for (k, item) in t.iter() {
                        match item.as_value() {
                            Some(v) => set_keeping_comment(old, k, v.clone()),
                            None => {
                                old.insert(k, item.clone());
                            }
                        }
                    }
                }
                None => pairs.push(t),
            }
        }
        doc.insert("pairs", Item::ArrayOfTables(pairs));
        if let Some(h) = self.plate.as_ref().and_then(|p| p.horizon)
            && let Some(plate) = doc.get_mut("plate").and_then(Item::as_table_mut)
        {
            plate.insert("horizon_px", value(h.horizon_px));
            plate.insert("camera_height_m", value(h.camera_height_m));
        }
        doc.to_string()
    }
}

/// Sets `key` of `table` to `v`, keeping the comment and spacing around the value it
/// replaces.
fn set_keeping_comment(table: &mut toml_edit::Table, key: &str, mut v: toml_edit::Value) {
    match table.get_mut(key) {
        Some(toml_edit::Item::Value(old)) => {
            *v.decor_mut() = old.decor().clone();
            *old = v;
        }
        _ => {
            table.insert(key, toml_edit::Item::Value(v));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn saved_scenes_parse_back_with_their_pairs_and_params_and_keep_comments() {
        let text = include_str!("../../../../examples/demo-road.toml");
        let mut scene = Scene::parse(text, "demo-road.toml", Path::new(".")).unwrap();
        scene.params[7] = 4.2e-5;
        scene.pairs.pop();
        scene.pairs[0].pair.destination = [0.5, 0.2, 310.0];
        let saved = scene.to_toml();
        assert!(
            saved.contains("# Built-in demo: a hot desert road"),
            "comments survive"
        );
        let back = Scene::parse(&saved, "saved.toml", Path::new(".")).unwrap();
        assert_eq!(back.params, scene.params);
        assert_eq!(back.pairs, scene.pairs);
        assert_eq!(back.geometry, scene.geometry);
        assert_eq!(back.camera, scene.camera);
    }

    #[test]
    fn comments_inside_params_and_pairs_survive_a_save() {
        let text = "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 1000.0]\n\
                    fov_y_deg = 2.0\nwidth = 64\nheight = 32\n\
                    [atmosphere]\nmodel = \"logistic\"\n\
                    [atmosphere.params]\n# the layer's height\nh_ciso = 8.0  # metres\n\
                    [[pairs]]\n# the ship\nname = \"ship\"\nsource = [0.0, 2.0, 1000.0]\n\
                    destination = [0.0, 2.5, 1000.0]  # half a metre up\n";
        let mut scene = Scene::parse(text, "c.toml", Path::new(".")).unwrap();
        scene.params[3] = 9.5;
        scene.pairs[0].pair.destination = [0.0, 3.0, 1000.0];
        let saved = scene.to_toml();
        for comment in [
            "# the layer's height",
            "# metres",
            "# the ship",
            "# half a metre up",
        ] {
            assert!(saved.contains(comment), "{comment} lost:\n{saved}");
        }
        let back = Scene::parse(&saved, "saved.toml", Path::new(".")).unwrap();
        assert_eq!((back.params, back.pairs), (scene.params, scene.pairs));
    }

    #[test]
    fn saved_keyed_scenes_keep_their_keys_segments_and_interpolation() {
        let text = include_str!("../../../../examples/sea-rising.toml");
        let mut scene = Scene::parse(text, "sea-rising.toml", Path::new(".")).unwrap();
        scene.motion.pairs[0].keys[1].1[4] = 15.0;
        let saved = scene.to_toml();
        let back = Scene::parse(&saved, "saved.toml", Path::new(".")).unwrap();
        assert_eq!(back.motion, scene.motion);
        assert_eq!(back.at_frame(30).pairs, scene.at_frame(30).pairs);
    }
}
