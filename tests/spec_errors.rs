//! Bad input gets a clear error that names the field: never a panic, a hang or a
//! silent wrong answer. Each case edits the valid Brewer spec in one place.

use carcass::spec::TireSpec;
use carcass_core::grid::{Grid, Route};
use serde_json::{json, Value};

fn brewer() -> Value {
    serde_json::from_slice(
        &std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/cases/brewer-32x8.8.json"
        ))
        .unwrap(),
    )
    .unwrap()
}

/// The error for `doc`, as "path: message", from parsing or from validation.
fn error_of(doc: &Value) -> String {
    let bytes = serde_json::to_vec(doc).unwrap();
    match TireSpec::from_json(&bytes) {
        Err(e) => format!("{}: {}", e.path, e.message),
        Ok(spec) => match spec.validate() {
            Err(e) => e.to_string(),
            Ok(_) => panic!("expected an error for {doc}"),
        },
    }
}

fn with(edit: impl FnOnce(&mut Value)) -> Value {
    let mut doc = brewer();
    edit(&mut doc);
    doc
}

#[test]
fn the_case_itself_is_valid() {
    let spec = TireSpec::from_json(&serde_json::to_vec(&brewer()).unwrap()).unwrap();
    spec.validate().unwrap();
}

#[test]
fn each_bad_input_names_its_field() {
    let cases: Vec<(Value, &str, &str)> = vec![
        (
            with(|d| d["colour"] = json!("red")),
            "colour",
            "unknown field `colour`",
        ),
        (
            with(|d| d["units"] = json!("furlongs")),
            "units",
            "unknown variant",
        ),
        (
            with(|d| d["laminate"][0]["abd"][3][4] = json!(30.0)),
            "laminate[0].abd[4][3]",
            "must be symmetric",
        ),
        (
            with(|d| {
                d["laminate"][0]["abd"][3][4] = json!(30.0);
                d["laminate"][0]["abd"][4][3] = json!(30.0);
            }),
            "laminate[0].abd",
            "positive definite",
        ),
        (
            with(|d| {
                d["laminate"][0] = json!({
                    "from": 0,
                    "to": 1,
                    "isotropic": {"youngs_modulus": 1e7, "poisson_ratio": 0.3, "thickness": -0.1},
                })
            }),
            "laminate[0].isotropic.thickness",
            "must be positive",
        ),
        (
            with(|d| {
                d["laminate"][0] = json!({
                    "from": 0,
                    "to": 1,
                    "plies": [{
                        "angle_from_meridian_deg": 30,
                        "thickness": 0.1,
                        "cord_rubber": {
                            "cord_modulus": 4e5,
                            "cord_poisson": 0.3,
                            "rubber_modulus": 800,
                            "rubber_poisson": 0.49,
                            "cord_volume_fraction": 1.2,
                        },
                    }],
                })
            }),
            "laminate[0].plies[0].cord_rubber.cord_volume_fraction",
            "between 0 and 1",
        ),
        (
            with(|d| d["laminate"][0]["to"] = json!(0.5)),
            "laminate[0].to",
            "must end at 1",
        ),
        (
            with(|d| d["laminate"][0]["abd"][0][0] = json!(f64::MAX)),
            "laminate[0].abd",
            "",
        ),
        (
            with(|d| d["meridian"]["chain"]["segments"][1]["arc"]["center"] = json!([4.0, 0.5])),
            "meridian.chain.segments[1]",
            "",
        ),
        (
            with(|d| {
                d["meridian"]["chain"]["segments"] =
                    json!([{"line": {"to": [12.0, -3.0]}}, {"line": {"to": [12.0, 3.0]}}])
            }),
            "meridian.chain.segments[1]",
            "kink",
        ),
        (
            with(|d| d["meridian"]["chain"]["start"] = json!([-1.0, -3.5])),
            "meridian.chain.start",
            "off its axis",
        ),
        (
            with(|d| {
                d["meridian"] = json!({
                    "chain": {
                        "start": [2.0, -3.0],
                        "segments": [{
                            "arc": {"center": [2.0, 0.0], "to": [2.0, 3.0], "direction": "cw"},
                        }],
                    },
                })
            }),
            "meridian.chain.segments[0]",
            "axis",
        ),
        (
            with(|d| {
                d["meridian"] =
                    json!({"spline": {"points": [[9.0, -3.0], [9.0, -3.0], [14.0, 0.0]]}})
            }),
            "meridian.spline.points[1]",
            "repeats",
        ),
        (
            with(|d| {
                d["meridian"] = json!({"chain": {"start": [11.0, -3.5], "segments": [
                    {"arc": {"center": [11.0, 0.0], "to": [11.0, 3.5], "direction": "ccw"}},
                    {"arc": {"center": [11.0, 0.0], "to": [11.0, -3.5]}}]}})
            }),
            "meridian.chain.segments[1].to",
            "closes on itself",
        ),
        (
            with(|d| {
                d["meridian"] = json!({"chain": {"start": [11.0, -3.5], "segments": [
                    {"arc": {"center": [11.0, 0.0], "to": [11.0, -3.5], "direction": "ccw"}}]}})
            }),
            "meridian.chain.segments[0].arc.to",
            "full circle would close the meridian",
        ),
        (
            with(
                |d| d["meridian"] = json!({"spline": {"points": [[9.0, -3.0], [14.0, 0.0], [9.0, 3.0], [7.0, 0.0], [9.0, -3.0]]}}),
            ),
            "meridian.spline.points[4]",
            "closes on itself",
        ),
        (
            with(|d| d["supports"]["start"] = json!("glued")),
            "supports.start",
            "did not match",
        ),
        (
            with(|d| d["loads"]["pressure"] = json!("high")),
            "loads.pressure",
            "invalid type",
        ),
        (
            with(|d| {
                d["loads"]["point"] = json!([{"s": 99.0, "xi_deg": 0, "force": {"normal": 1}}])
            }),
            "loads.point[0].s",
            "on the meridian",
        ),
        (
            with(|d| {
                d["loads"]["patch"] = json!([{"s": [3.0, 2.0], "xi_deg": [0, 10], "traction": {}}])
            }),
            "loads.patch[0].s",
            "interval",
        ),
        (
            with(|d| d["grid"] = json!({"n_phi": 3, "n_xi": 180})),
            "grid.n_phi",
            "at least",
        ),
        (
            with(|d| d["grid"] = json!({"n_phi": 61})),
            "grid",
            "missing field `n_xi`",
        ),
        (
            with(|d| d["grid"] = json!({"n_phi": 4001, "n_xi": 180})),
            "grid.n_phi",
            "round-off",
        ),
        (
            with(
                |d| d["grid"] = json!({"n_phi": 61, "n_xi": 180, "spacing": {"beads": {"ratio": 0.5, "width": 1}}}),
            ),
            "grid.spacing.beads.ratio",
            "from 1",
        ),
        (
            with(
                |d| d["grid"] = json!({"n_phi": 61, "n_xi": 180, "spacing": {"refine": [{"s": [3, 2], "ratio": 4, "width": 1}]}}),
            ),
            "grid.spacing.refine[0].s",
            "interval",
        ),
        (
            with(
                |d| d["grid"] = json!({"n_phi": 61, "n_xi": 180, "spacing": {"beads": {"ratio": 1000, "width": 0.2}}}),
            ),
            "grid.spacing",
            "from one interval to the next",
        ),
        // What a hostile but fair client sent, and registration accepted.
        (
            with(|d| {
                d["meridian"] = json!({"spline": {"points": [[6, -2], [8, 2], [8, -2], [6, 2]]}})
            }),
            "meridian.spline.points",
            "crosses itself",
        ),
        (
            with(|d| {
                d["meridian"] = json!({"chain": {"start": [5, -2], "segments": [
                    {"line": {"to": [5, 0]}},
                    {"arc": {"to": [6, -1], "center": [6, 0], "direction": "cw"}},
                    {"line": {"to": [4, -1]}},
                ]}})
            }),
            "meridian.chain.segments",
            "crosses itself",
        ),
        (
            with(|d| d["grid"] = json!({"n_phi": 100000, "n_xi": 100000})),
            "grid.n_phi",
            "at most 2001",
        ),
        (
            with(|d| {
                d["laminate"] = json!([{"from": 0, "to": 1, "isotropic":
                    {"youngs_modulus": 1e5, "poisson_ratio": 0.3, "thickness": 1e6}}])
            }),
            "laminate[0].isotropic.thickness",
            "not a shell",
        ),
        (
            with(|d| {
                d["laminate"] = json!([{"from": 0, "to": 1, "isotropic":
                    {"youngs_modulus": 1e308, "poisson_ratio": 0.3, "thickness": 0.1}}])
            }),
            "laminate[0].isotropic.youngs_modulus",
            "stiffer than diamond",
        ),
        (
            with(|d| {
                d["laminate"] = json!([{"from": 0, "to": 1, "plies": [{
                    "angle_from_meridian_deg": 30, "thickness": 0.1,
                    "cord_rubber": {"cord_modulus": 3e9, "cord_poisson": 0.3,
                        "rubber_modulus": 1000, "rubber_poisson": 0.49,
                        "cord_volume_fraction": 0.3}}]}])
            }),
            "laminate[0].plies[0].cord_rubber.cord_modulus",
            "stiffer than diamond",
        ),
        (
            with(|d| d["laminate"][0]["abd"][0][0] = json!(1e308)),
            "laminate[0].abd[0][0]",
            "stiffer than diamond",
        ),
        (
            with(|d| d["laminate"][0]["abd"][3][3] = json!(1e308)),
            "laminate[0].abd[3][3]",
            "not a shell",
        ),
        (
            with(|d| d["meridian"]["chain"]["start"] = json!([1e150, -3.5])),
            "meridian.chain.start",
            "within 1e4",
        ),
        // A cylinder of radius 1e150 (cases/clamped-cylinder.json's meridian, scaled).
        (
            with(|d| {
                d["meridian"] = json!({"chain": {"start": [1e150, 0.0],
                    "segments": [{"line": {"to": [1e150, 12.5]}}]}})
            }),
            "meridian.chain.start",
            "within 1e4",
        ),
        (
            with(|d| drop(d.as_object_mut().unwrap().remove("supports"))),
            "supports",
            "missing field `supports`",
        ),
    ];
    for (doc, field, words) in cases {
        let err = error_of(&doc);
        assert!(
            err.starts_with(field),
            "expected the error to name {field:?}, got {err:?}"
        );
        assert!(err.contains(words), "expected {words:?} in {err:?}");
    }
}

/// A number too large for a double (the JSON way to smuggle in an infinity) is
/// refused by the parser with its path.
#[test]
fn an_overflowing_number_is_refused_with_its_path() {
    let text = serde_json::to_string(&brewer())
        .unwrap()
        .replace("\"pressure\":95.0", "\"pressure\":1e400");
    assert!(text.contains("1e400"));
    let err = TireSpec::from_json(text.as_bytes()).unwrap_err();
    assert_eq!(err.path, "loads.pressure");
    assert!(err.message.contains("out of range"), "{}", err.message);
}

/// A grid beyond the memory budget is refused before anything is allocated.
#[test]
fn a_grid_beyond_the_budget_is_refused() {
    let grid = Grid::new(2001, 7200, "grid").unwrap();
    let err = grid
        .check_budget(Route::Direct, 2 << 30)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("grid:") && err.contains("over the budget"),
        "{err}"
    );
    assert!(grid.check_budget(Route::Fourier, 2 << 30).is_err());
    Grid::new(61, 180, "grid")
        .unwrap()
        .check_budget(Route::Fourier, 2 << 30)
        .unwrap();
}

/// The same spec, whatever its formatting and key order, has the same content id;
/// a changed number changes it.
#[test]
fn content_id_is_stable() {
    let doc = brewer();
    let a = TireSpec::from_json(&serde_json::to_vec(&doc).unwrap()).unwrap();
    let b = TireSpec::from_json(serde_json::to_string_pretty(&doc).unwrap().as_bytes()).unwrap();
    assert_eq!(a.id(), b.id());
    assert_eq!(a.id().len(), 32);
    let c = TireSpec::from_json(
        &serde_json::to_vec(&with(|d| d["loads"]["pressure"] = json!(96.0))).unwrap(),
    )
    .unwrap();
    assert_ne!(a.id(), c.id());
}

/// A key given twice is refused with its path, at the top and nested.
#[test]
fn a_duplicate_key_is_refused_with_its_path() {
    let text = serde_json::to_string(&brewer()).unwrap();
    for (from, to, path) in [
        (
            "\"units\":\"inch-pound\"",
            "\"units\":\"SI\",\"units\":\"inch-pound\"",
            "units",
        ),
        (
            "\"pressure\":95.0",
            "\"pressure\":95.0,\"pressure\":96.0",
            "loads.pressure",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let doubled = text.replacen(from, to, 1);
        let err = TireSpec::from_json(doubled.as_bytes()).unwrap_err();
        assert_eq!(err.path, path, "{}", err.message);
        assert!(err.message.contains("duplicate field"), "{}", err.message);
    }
}

/// The Brewer spec with every object of the schema in it at least once: plies of
/// both kinds, an isotropic region, supports by degree of freedom, every load and a
/// graded grid. It parses (it need not validate).
fn every_object() -> Value {
    with(|d| {
        let laminate = d["laminate"].as_array_mut().unwrap();
        laminate[0]["to"] = json!(0.5);
        laminate.push(json!({
            "from": 0.5, "to": 1.0,
            "plies": [
                {"angle_from_meridian_deg": 30.0, "thickness": 0.05,
                 "lamina": {"e1": 1e6, "e2": 1e5, "g12": 5e4, "nu12": 0.3}},
                {"angle_from_meridian_deg": -30.0, "thickness": 0.05,
                 "cord_rubber": {"cord_modulus": 1e6, "cord_poisson": 0.3,
                                 "rubber_modulus": 500.0, "rubber_poisson": 0.49,
                                 "cord_volume_fraction": 0.2}}
            ]
        }));
        laminate.push(json!({
            "from": 0.9, "to": 1.0,
            "isotropic": {"youngs_modulus": 1e5, "poisson_ratio": 0.3, "thickness": 0.2}
        }));
        d["supports"]["end"] =
            json!({"u": "fixed", "v": "fixed", "w": "fixed", "rotation": "free"});
        d["loads"] = json!({
            "pressure": 95.0,
            "point": [{"s": 8.0, "xi_deg": 0.0, "force": {"normal": -10.0}}],
            "patch": [{"s": [7.0, 9.0], "xi_deg": [-5.0, 5.0], "traction": {"normal": -1.0}}],
            "edge": [{"at": "start", "force_per_length": {"meridional": 1.0}, "moment_per_length": 0.5}],
            "spin": {"speed_rad_s": 10.0, "areal_density": 1e-4}
        });
        d["grid"] = json!({
            "n_phi": 61, "n_xi": 180,
            "spacing": {"beads": {"ratio": 5.0, "width": 1.0},
                        "refine": [{"s": 8.0, "ratio": 2.0, "width": 1.0}]}
        });
    })
}

/// Every object node of `doc` with its JSON path in the parser's notation.
fn objects(doc: &Value, path: &str, out: &mut Vec<String>) {
    match doc {
        Value::Object(m) => {
            out.push(if path.is_empty() {
                ".".into()
            } else {
                path.into()
            });
            for (k, v) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                objects(v, &p, out);
            }
        }
        Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                objects(v, &format!("{path}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// The node of `doc` at a path from [`objects`].
fn node_at<'a>(doc: &'a mut Value, path: &str) -> &'a mut Value {
    if path == "." {
        return doc;
    }
    let mut node = doc;
    for part in path.split('.') {
        let (key, indices) = part.split_once('[').map_or((part, ""), |(k, i)| (k, i));
        node = &mut node[key];
        for i in indices.split('[').filter(|i| !i.is_empty()) {
            node = &mut node[i.trim_end_matches(']').parse::<usize>().unwrap()];
        }
    }
    node
}

/// serde's derived `Deserialize` for a struct also takes a sequence of its fields in
/// order; the schema says object. Each object of the spec written as an array of its
/// values is refused at its own path, not read as the object (nor refused deeper in).
#[test]
fn an_array_where_the_schema_says_object_is_refused_at_its_path() {
    let doc = every_object();
    TireSpec::from_json(&serde_json::to_vec(&doc).unwrap()).unwrap();
    let mut paths = Vec::new();
    objects(&doc, "", &mut paths);
    assert!(paths.len() > 30, "{paths:?}");
    for path in paths {
        let mut edited = doc.clone();
        let node = node_at(&mut edited, &path);
        *node = Value::Array(node.as_object().unwrap().values().cloned().collect());
        let err = TireSpec::from_json(&serde_json::to_vec(&edited).unwrap())
            .expect_err(&format!("an array at {path} was accepted"));
        assert_eq!(err.path, path, "{}", err.message);
    }
    // The fields in their declared order, which the derived sequence form reads as
    // the object itself: refused, saying an object is expected.
    let b = brewer();
    let supports = json!(["fixed", "fixed", "fixed", "free"]);
    for (edited, path) in [
        (
            json!([
                b["name"],
                b["notes"],
                b["units"],
                b["meridian"],
                b["laminate"],
                b["supports"],
                b["loads"],
                b["grid"]
            ]),
            ".",
        ),
        (with(|d| d["grid"] = json!([61, 180])), "grid"),
        (with(|d| d["loads"] = json!([95.0])), "loads"),
        (
            with(|d| d["supports"]["start"] = supports.clone()),
            "supports.start",
        ),
        (
            with(|d| {
                d["meridian"]["chain"] = json!([[9.125, -3.5], d["meridian"]["chain"]["segments"]])
            }),
            "meridian.chain",
        ),
        (
            with(|d| {
                d["meridian"]["chain"]["segments"][1]["arc"] =
                    json!([[14.720845, 0.763057], [4.75, 0.0]])
            }),
            "meridian.chain.segments[1].arc",
        ),
        (
            with(|d| d["loads"]["point"] = json!([[8.0, 0.0, []]])),
            "loads.point[0]",
        ),
    ] {
        let err = TireSpec::from_json(&serde_json::to_vec(&edited).unwrap())
            .expect_err(&format!("an array at {path} was accepted"));
        assert_eq!(err.path, path, "{}", err.message);
        if path != "supports.start" {
            assert!(
                err.message.contains("expected an object"),
                "{path}: {}",
                err.message
            );
        }
    }
}
