//! A dataset folder (`digitus dataset`): `manifest.json`, the clouds (`laser/pose_KK.ply`,
//! `white_light/pose_KK.ply`, see [`super::PlyCloud`]), `inclinometer.csv`, and apart from
//! them `truth/truth.json`, so the folder can be handed out without its truth; and the
//! estimates file a user scores against it (`digitus score DIR --estimates EST.json`).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::error::ExchangeError;
use super::pose_at;
use super::reconstruct::{axes_of, joint_deg_of, known_keys};
use crate::reconstruct::PoseEstimate;
use crate::scenario::Scenario;
use crate::{PerPhalanx, Phalanx, Source};

/// `manifest.json`: what the folder holds, and the nominal finger a reconstruction may use.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Manifest {
    /// The scenario's name.
    pub dataset: String,
    pub finger: ManifestFinger,
    pub paints: Paints,
    pub motor_deg: Vec<f64>,
    pub files: Vec<ManifestFile>,
    pub inclinometer: ManifestTable,
    /// How to score estimates of the folder's poses.
    pub estimates: &'static str,
}

/// The nominal finger: what the built-in reconstruction is told.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ManifestFinger {
    pub radius_mm: [f64; 3],
    pub length_mm: [f64; 3],
    pub phalanges: [Phalanx; 3],
}

/// The white-light paints, RGB.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Paints {
    #[serde(flatten)]
    pub phalanges: PerPhalanx<[u8; 3]>,
    pub base: [u8; 3],
    pub table: [u8; 3],
}

impl Paints {
    /// From the scenario's five paints: proximal, medial, distal, base, table.
    pub fn of(colours: &[[u8; 3]; 5]) -> Paints {
        Paints {
            phalanges: PerPhalanx::from_fn(|p| colours[p.index()]),
            base: colours[3],
            table: colours[4],
        }
    }
}

/// One cloud of the folder.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ManifestFile {
    pub source: Source,
    pub pose: usize,
    pub motor_deg: f64,
    /// Relative to the folder.
    pub path: String,
}

/// A table of the folder.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ManifestTable {
    pub path: &'static str,
    pub columns: [&'static str; 3],
}

/// The manifest's `estimates` line.
pub const ESTIMATES_HELP: &str = "score with `digitus score DIR --estimates EST.json`: {\"poses\":[{\"source\":\"laser\"|\"white_light\",\"motor_deg\":…,\"joint_deg\":{\"proximal\":…,\"medial\":…,\"distal\":…}}, …]}";

/// `truth/truth.json`. Joint angles in degrees per pose: proximal, medial, distal; the proximal
/// one absolute (scoring makes it relative to each source's reference pose).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetTruth {
    pub scenario: Scenario,
    pub seed: u64,
    pub motor_deg: Vec<f64>,
    pub laser_joint_deg: Vec<[f64; 3]>,
    pub white_light_joint_deg: Vec<[f64; 3]>,
    /// Each inclinometer mounting's own run without the sensor's mass (proximal, medial,
    /// distal mounting): what its readings are scored against.
    pub inclinometer_joint_deg: [Vec<[f64; 3]>; 3],
    /// The same runs with the sensor's mass on the phalanx: the finger as it was read.
    pub inclinometer_loaded_joint_deg: [Vec<[f64; 3]>; 3],
    /// The nominal finger (no run-to-run variation), proximal relative to the first pose.
    pub nominal_joint_deg: Vec<[f64; 3]>,
}

impl DatasetTruth {
    /// Reads `truth/truth.json`; `file` names it in errors.
    /// The truth is checked against itself: its scenario must be valid, its motor angles
    /// those of the scenario's sweep, and every angle list one finite row per pose.
    pub fn read(bytes: &[u8], file: &str) -> Result<DatasetTruth, ExchangeError> {
        let doc = |message: String| ExchangeError::Document {
            file: file.to_string(),
            message,
        };
        let t: DatasetTruth = serde_json::from_slice(bytes)
            .map_err(|e| doc(format!("expected a digitus dataset truth: {e}")))?;
        if let Some((key, why)) = crate::scenario::validate(&t.scenario).into_iter().next() {
            return Err(doc(format!("scenario.{key}: {why}")));
        }
        let sweep = t.scenario.sweep.motor_angles_deg();
        let same_sweep = sweep.len() == t.motor_deg.len()
            && sweep
                .iter()
                .zip(&t.motor_deg)
                .all(|(a, b)| (a - b).abs() < super::MOTOR_DEG_TOLERANCE);
        if !same_sweep {
            return Err(doc(format!(
                "motor_deg: expected the {} motor angles of the scenario's sweep, found {} that differ",
                sweep.len(),
                t.motor_deg.len()
            )));
        }
        let n = t.motor_deg.len();
        let mut lists: Vec<(String, &Vec<[f64; 3]>)> = vec![
            ("laser_joint_deg".into(), &t.laser_joint_deg),
            ("white_light_joint_deg".into(), &t.white_light_joint_deg),
            ("nominal_joint_deg".into(), &t.nominal_joint_deg),
        ];
        for (p, v) in Phalanx::ALL.iter().zip(&t.inclinometer_joint_deg) {
            lists.push((format!("inclinometer_joint_deg ({p} mounting)"), v));
        }
        for (p, v) in Phalanx::ALL.iter().zip(&t.inclinometer_loaded_joint_deg) {
            lists.push((format!("inclinometer_loaded_joint_deg ({p} mounting)"), v));
        }
        for (key, rows) in lists {
            if rows.len() != n {
                return Err(doc(format!(
                    "{key}: expected {n} rows, one per pose of the sweep, found {}",
                    rows.len()
                )));
            }
            if let Some(k) = rows.iter().position(|r| r.iter().any(|x| !x.is_finite())) {
                return Err(doc(format!(
                    "{key}[{k}]: expected finite angles, found {:?}",
                    rows[k]
                )));
            }
        }
        Ok(t)
    }
}

/// The scanners' estimates of a sweep's poses, read from an estimates file: per pose the
/// estimate or why there is none (missing, malformed, duplicated), and the entries that belong
/// to no pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimates {
    pub laser: Vec<Result<PoseEstimate, String>>,
    pub white_light: Vec<Result<PoseEstimate, String>>,
    /// Entries that belong to no pose, each with the file, the entry's index and what was
    /// expected.
    pub problems: Vec<String>,
}

/// Reads an estimates file, `{"poses":[{"source":…, "motor_deg":…, "joint_deg":{…},
/// "axes":[…]}, …]}`, for the sweep's motor angles `motor`. A malformed entry fails its pose
/// only; a file that is not such a document is an error.
pub fn read_estimates(bytes: &[u8], file: &str, motor: &[f64]) -> Result<Estimates, ExchangeError> {
    let doc = |message: String| ExchangeError::Document {
        file: file.to_string(),
        message,
    };
    let v: Value = serde_json::from_slice(bytes).map_err(|e| doc(format!("expected JSON: {e}")))?;
    let entries = v
        .get("poses")
        .and_then(Value::as_array)
        .ok_or_else(|| doc("expected {\"poses\": [ … ]} at the top".into()))?;
    known_keys(&v, &["poses"], "").map_err(doc)?;
    let mut problems = Vec::new();
    let laser = estimates_of(file, entries, Source::Laser, motor, &mut problems);
    let white_light = estimates_of(file, entries, Source::WhiteLight, motor, &mut problems);
    Ok(Estimates {
        laser,
        white_light,
        problems,
    })
}

/// The keys of an estimates file's entry.
const ENTRY_KEYS: [&str; 4] = ["source", "motor_deg", "joint_deg", "axes"];

fn found(v: Option<&Value>) -> String {
    v.map_or("nothing".to_string(), |v| v.to_string())
}

/// The estimates of one source, per pose of the sweep. Entries of no scanner are reported
/// with the first source's pass, so that every problem is listed once, in entry order.
fn estimates_of(
    file: &str,
    entries: &[Value],
    source: Source,
    motor: &[f64],
    problems: &mut Vec<String>,
) -> Vec<Result<PoseEstimate, String>> {
    let mut out: Vec<Option<Result<PoseEstimate, String>>> = vec![None; motor.len()];
    let mut first: Vec<Option<usize>> = vec![None; motor.len()];
    for (i, e) in entries.iter().enumerate() {
        let at = format!("{file}: poses[{i}]");
        let src = e.get("source").and_then(Value::as_str);
        if !Source::SCANNERS.iter().any(|s| Some(s.name()) == src) {
            if source == Source::SCANNERS[0] {
                problems.push(format!(
                    "{at}: expected \"source\": \"laser\" or \"white_light\", found {}",
                    found(e.get("source"))
                ));
            }
            continue;
        }
        if src != Some(source.name()) {
            continue;
        }
        let Some(m) = e.get("motor_deg").and_then(Value::as_f64) else {
            problems.push(format!(
                "{at}: expected a number \"motor_deg\", found {}",
                found(e.get("motor_deg"))
            ));
            continue;
        };
        let Some(k) = pose_at(motor, m) else {
            problems.push(format!(
                "{at}: motor_deg {m} is not a pose of the sweep ({motor:?})"
            ));
            continue;
        };
        let parsed = known_keys(e, &ENTRY_KEYS, &at)
            .and_then(|()| {
                e.get("joint_deg")
                    .ok_or_else(|| format!("{at}: joint_deg: missing"))
            })
            .and_then(|j| joint_deg_of(j, &format!("{at}: joint_deg")))
            .and_then(|joint_deg| {
                let axes = match e.get("axes") {
                    None | Some(Value::Null) => None,
                    Some(a) => Some(axes_of(a, &format!("{at}: axes"))?),
                };
                Ok(PoseEstimate { joint_deg, axes })
            });
        out[k] = Some(match first[k] {
            Some(f) => Err(format!(
                "{file}: two estimates for {source} at {m}°: poses[{f}] and poses[{i}]"
            )),
            None => parsed,
        });
        first[k].get_or_insert(i);
    }
    out.into_iter()
        .enumerate()
        .map(|(k, r)| {
            r.unwrap_or_else(|| Err(format!("{file}: no estimate for {source} at {}°", motor[k])))
        })
        .collect()
}

/// The columns of `inclinometer.csv`: one row per mounting and pose, the inclination empty
/// where the sensor read none.
pub const INCLINOMETER_COLUMNS: [&str; 3] = ["motor_deg", "mounting", "inclination_deg"];

/// `inclinometer.csv` of the readings per mounting (the phalanx the sensor rode) and pose.
pub fn write_inclinometer_csv(
    motor: &[f64],
    readings_deg: PerPhalanx<&[Option<f64>]>,
) -> Result<Vec<u8>, ExchangeError> {
    let err = |e: String| ExchangeError::Document {
        file: "inclinometer.csv".into(),
        message: e,
    };
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(INCLINOMETER_COLUMNS)
        .map_err(|e| err(e.to_string()))?;
    for (mounting, readings) in readings_deg.iter() {
        for (k, r) in readings.iter().enumerate() {
            csv.write_record([
                format!("{}", motor[k]),
                mounting.name().to_string(),
                r.map(|v| format!("{v}")).unwrap_or_default(),
            ])
            .map_err(|e| err(e.to_string()))?;
        }
    }
    csv.into_inner().map_err(|e| err(e.to_string()))
}

/// Reads `inclinometer.csv` for the sweep's motor angles: per mounting and pose, the reading
/// (None where the file's cell is empty: the sensor read none). `file` names it in errors,
/// with the line: the header must be [`INCLINOMETER_COLUMNS`], and every motor angle of the
/// sweep must have exactly one row per mounting.
pub fn read_inclinometer_csv(
    bytes: &[u8],
    file: &str,
    motor: &[f64],
) -> Result<PerPhalanx<Vec<Option<f64>>>, ExchangeError> {
    let doc = |message: String| ExchangeError::Document {
        file: file.to_string(),
        message,
    };
    let mut r = csv::Reader::from_reader(bytes);
    let expected = INCLINOMETER_COLUMNS.join(",");
    let header = r
        .headers()
        .map_err(|e| doc(format!("line 1: expected the header `{expected}`: {e}")))?;
    if header.iter().ne(INCLINOMETER_COLUMNS) {
        return Err(doc(format!(
            "line 1: expected the header `{expected}`, found `{}`",
            header.iter().collect::<Vec<_>>().join(",")
        )));
    }
    let mut out = PerPhalanx::from_fn(|_| vec![None; motor.len()]);
    let mut line_of = PerPhalanx::from_fn(|_| vec![None; motor.len()]);
    let mut rec = csv::StringRecord::new();
    loop {
        match r.read_record(&mut rec) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                let line = crate::csv_line::line(bytes, e.position().unwrap_or(r.position()));
                return Err(doc(format!("line {line}: {e}")));
            }
        }
        let line = crate::csv_line::line(bytes, rec.position().unwrap_or(r.position()));
        let bad = |what: &str| {
            doc(format!(
                "line {line}: expected {what}, found `{}`",
                rec.iter().collect::<Vec<_>>().join(",")
            ))
        };
        if rec.len() != INCLINOMETER_COLUMNS.len() {
            return Err(bad(&format!(
                "{} columns ({expected})",
                INCLINOMETER_COLUMNS.len()
            )));
        }
        let m: f64 = rec
            .get(0)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| bad("a motor_deg"))?;
        let k = pose_at(motor, m).ok_or_else(|| bad("a motor angle of the sweep"))?;
        let mounting: Phalanx = rec
            .get(1)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| bad("a mounting: proximal, medial or distal"))?;
        if let Some(first) = line_of[mounting][k] {
            return Err(bad(&format!(
                "one reading per motor angle and mounting (line {first} already gives {m}° on the {mounting})"
            )));
        }
        line_of[mounting][k] = Some(line);
        out[mounting][k] = match rec.get(2).unwrap_or("") {
            "" => None,
            v => Some(
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && x.abs() <= 360.0)
                    .ok_or_else(|| bad("an inclination_deg: a finite angle within ±360°"))?,
            ),
        };
    }
    let missing: Vec<String> = line_of
        .iter()
        .flat_map(|(mounting, lines)| {
            lines
                .iter()
                .enumerate()
                .filter(|(_, l)| l.is_none())
                .map(move |(k, _)| format!("{}° on the {mounting}", motor[k]))
        })
        .collect();
    if let Some(first) = missing.first() {
        let more = match missing.len() {
            1 => String::new(),
            n => format!(" and {} more", n - 1),
        };
        return Err(doc(format!(
            "no row for motor_deg {first} mounting{more}: expected one row per motor angle of the \
             sweep and mounting (an empty inclination_deg where the sensor read none)"
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A JSON value of any shape, a few levels deep, with the numbers a hostile file would use.
    fn any_json() -> impl proptest::strategy::Strategy<Value = Value> {
        use proptest::prelude::*;
        let leaf = prop_oneof![
            Just(Value::Null),
            any::<bool>().prop_map(Value::Bool),
            prop_oneof![
                any::<f64>(),
                Just(0.0),
                Just(36.0),
                Just(1e308),
                Just(-1e308),
                Just(5e-324)
            ]
            .prop_map(|x| serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)),
            "[a-z_]{0,12}".prop_map(Value::String),
        ];
        leaf.prop_recursive(4, 48, 6, |inner| {
            prop_oneof![
                proptest::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
                proptest::collection::vec(
                    (
                        prop_oneof![
                            Just("poses".to_string()),
                            Just("source".to_string()),
                            Just("laser".to_string()),
                            Just("motor_deg".to_string()),
                            Just("joint_deg".to_string()),
                            Just("axes".to_string()),
                            Just("medial".to_string()),
                            "[a-z]{1,6}"
                        ],
                        inner
                    ),
                    0..6
                )
                .prop_map(|kv| Value::Object(kv.into_iter().collect())),
            ]
        })
    }

    proptest::proptest! {
        /// Any bytes and any JSON shape: a document error or estimates, never a panic, and
        /// every estimate read has finite angles within ±360° and sane axes.
        #[test]
        fn the_estimates_reader_never_panics_and_lets_no_bad_number_through(
            bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..200),
            doc in any_json(),
        ) {
            let motor = [0.0, 36.0, 72.0];
            let _ = read_estimates(&bytes, "e.json", &motor);
            let text = Value::Object(
                [("poses".to_string(), Value::Array(vec![doc.clone(), doc]))]
                    .into_iter()
                    .collect(),
            )
            .to_string();
            if let Ok(e) = read_estimates(text.as_bytes(), "e.json", &motor) {
                for est in e.laser.iter().chain(&e.white_light).flatten() {
                    proptest::prop_assert!(est.joint_deg.iter().all(|x| x.is_finite() && x.abs() <= 360.0));
                    for a in est.axes.iter().flatten() {
                        let n = a.iter().map(|x| x * x).sum::<f64>().sqrt();
                        proptest::prop_assert!(n.is_finite() && n > 0.0);
                    }
                }
            }
        }

        /// The inclinometer table and a dataset's truth: any bytes give an error or a value.
        #[test]
        fn the_table_and_truth_readers_never_panic(
            bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..300),
            rows in proptest::collection::vec(("[-0-9.eE+naif]{0,8}", 0usize..4, "[-0-9.eENaif]{0,8}"), 0..8),
        ) {
            let motor = [0.0, 36.0, 72.0];
            let _ = read_inclinometer_csv(&bytes, "i.csv", &motor);
            let _ = DatasetTruth::read(&bytes, "truth.json");
            let mut csv = INCLINOMETER_COLUMNS.join(",") + "\n";
            for (m, k, v) in rows {
                let mounting = ["proximal", "medial", "distal", "thumb"][k];
                csv += &format!("{m},{mounting},{v}\n");
            }
            if let Ok(r) = read_inclinometer_csv(csv.as_bytes(), "i.csv", &motor) {
                for v in r.values().flatten().flatten() {
                    proptest::prop_assert!(v.is_finite() && v.abs() <= 360.0);
                }
            }
        }
    }

    #[test]
    fn inclinometer_csv_round_trips() {
        let motor = [0.0, 18.0, 36.0];
        let p = [Some(1.5), None, Some(-0.25)];
        let m = [Some(10.0), Some(11.0), Some(12.0)];
        let d = [None, None, Some(1e-3)];
        let bytes =
            write_inclinometer_csv(&motor, PerPhalanx::from_array([&p[..], &m, &d])).unwrap();
        let back = read_inclinometer_csv(&bytes, "i.csv", &motor).unwrap();
        assert_eq!(back.into_array(), [p.to_vec(), m.to_vec(), d.to_vec()]);
        let e = read_inclinometer_csv(
            b"motor_deg,mounting,inclination_deg\n5,medial,1\n",
            "i.csv",
            &motor,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("i.csv") && e.contains("line 2") && e.contains("motor angle of the sweep"),
            "{e}"
        );
    }

    /// The rows of `inclinometer.csv` for motor angles 0 and 18, every mounting read.
    fn full_table() -> String {
        let mut t = INCLINOMETER_COLUMNS.join(",") + "\n";
        for mounting in ["proximal", "medial", "distal"] {
            for m in [0, 18] {
                t += &format!("{m},{mounting},{m}.5\n");
            }
        }
        t
    }

    #[test]
    fn every_motor_angle_and_mounting_needs_its_row() {
        let motor = [0.0, 18.0];
        let read = |t: &str| read_inclinometer_csv(t.as_bytes(), "i.csv", &motor);
        let all = read(&full_table()).unwrap();
        assert_eq!(all.medial, vec![Some(0.5), Some(18.5)]);
        // An empty cell is a reading of none, as the writer writes it.
        let empty = read(&full_table().replace("18,medial,18.5", "18,medial,")).unwrap();
        assert_eq!(empty.medial, vec![Some(0.5), None]);
        let e = read(&full_table().replace("18,medial,18.5\n", ""))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("i.csv:")
                && e.contains("no row for motor_deg 18° on the medial mounting"),
            "{e}"
        );
        let e = read(INCLINOMETER_COLUMNS.join(",").as_str())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no row for motor_deg 0° on the proximal mounting and 5 more"),
            "{e}"
        );
    }

    #[test]
    fn the_inclinometer_header_must_be_its_columns() {
        let motor = [0.0, 18.0];
        let body = full_table().split_once('\n').unwrap().1.to_string();
        for header in [
            "a,b,c",
            "inclination_deg,mounting,motor_deg",
            "motor_deg,mounting",
            "motor_deg,mounting,inclination_deg,extra",
            "",
        ] {
            let e = read_inclinometer_csv(format!("{header}\n{body}").as_bytes(), "i.csv", &motor)
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(
                    "i.csv: line 1: expected the header `motor_deg,mounting,inclination_deg`"
                ),
                "{header}: {e}"
            );
        }
    }

    #[test]
    fn csv_errors_give_the_line_of_the_file() {
        let motor = [0.0, 18.0];
        // Blank lines are skipped by the reader but are lines of the file.
        let t = full_table()
            .replace("\n18,medial", "\n\n\n18,medial")
            .replace("18,medial,18.5", "18,medial,abc");
        let e = read_inclinometer_csv(t.as_bytes(), "i.csv", &motor)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 7: expected an inclination_deg"), "{e}");
        let t = full_table()
            .replace("\n18,medial", "\n\n18,medial")
            .replace("18,medial,18.5", "18,medial");
        let e = read_inclinometer_csv(t.as_bytes(), "i.csv", &motor)
            .unwrap_err()
            .to_string();
        assert!(e.contains("i.csv: line 6:"), "{e}");
        let t = full_table().replace("0,distal,0.5", "\n18,proximal,1");
        let e = read_inclinometer_csv(t.as_bytes(), "i.csv", &motor)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 7: expected one reading per motor angle and mounting (line 3 already"),
            "{e}"
        );
    }

    #[test]
    fn unknown_keys_of_an_estimates_file_are_named() {
        let motor = [0.0];
        let entry =
            r#"{"source":"laser","motor_deg":0,"joint_deg":{"proximal":0,"medial":1,"distal":2}"#;
        let read = |text: String| read_estimates(text.as_bytes(), "e.json", &motor);
        let ok = read(format!(r#"{{"poses":[{entry}}}]}}"#)).unwrap();
        assert!(ok.laser[0].is_ok() && ok.problems.is_empty());
        let e = read(format!(r#"{{"poses":[{entry}}}],"bogus":1}}"#))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("e.json:") && e.contains("unknown key `bogus` at the top"),
            "{e}"
        );
        let e = read(format!(r#"{{"poses":[{entry},"jointdeg":{{}}}}]}}"#)).unwrap();
        let why = e.laser[0].as_ref().unwrap_err();
        assert!(
            why.contains("e.json: poses[0]: unknown key `jointdeg`"),
            "{why}"
        );
        let thumb = entry.replace("\"distal\":2", "\"distal\":2,\"thumb\":5");
        let e = read(format!(r#"{{"poses":[{thumb}}}]}}"#)).unwrap();
        let why = e.laser[0].as_ref().unwrap_err();
        assert!(
            why.contains("poses[0]: joint_deg: unknown key `thumb`"),
            "{why}"
        );
        let axes = r#","axes":[[1,0,0],[1,0,0],{"direction":[1,0,0],"dir":[0,1,0]}]"#;
        let e = read(format!(r#"{{"poses":[{entry}{axes}}}]}}"#)).unwrap();
        let why = e.laser[0].as_ref().unwrap_err();
        assert!(why.contains("axes[2]: unknown key `dir`"), "{why}");
    }

    #[test]
    fn unknown_keys_of_a_dataset_truth_are_refused() {
        let scenario =
            crate::scenario::load_file(std::path::Path::new("scenarios/ci/quick.toml")).unwrap();
        let n = scenario.sweep.motor_angles_deg().len();
        let truth = DatasetTruth {
            motor_deg: scenario.sweep.motor_angles_deg(),
            scenario,
            seed: 1,
            laser_joint_deg: vec![[0.0; 3]; n],
            white_light_joint_deg: vec![[0.0; 3]; n],
            inclinometer_joint_deg: std::array::from_fn(|_| vec![[0.0; 3]; n]),
            inclinometer_loaded_joint_deg: std::array::from_fn(|_| vec![[0.0; 3]; n]),
            nominal_joint_deg: vec![[0.0; 3]; n],
        };
        let mut v = serde_json::to_value(&truth).unwrap();
        let read = |v: &Value| DatasetTruth::read(v.to_string().as_bytes(), "truth.json");
        assert_eq!(read(&v).unwrap(), truth);
        v["bogus"] = Value::from(1);
        let e = read(&v).unwrap_err().to_string();
        assert!(
            e.starts_with("truth.json:") && e.contains("unknown field `bogus`"),
            "{e}"
        );
    }

    #[test]
    fn estimates_fail_their_pose_with_the_place_and_name_the_strays() {
        let motor = [0.0, 18.0];
        let text = br#"{"poses":[
            {"source":"laser","motor_deg":0,"joint_deg":{"proximal":0,"medial":1,"distal":2}},
            {"source":"laser","motor_deg":18,"joint_deg":{"proximal":0,"medial":"x","distal":2}},
            {"source":"sonar","motor_deg":0},
            {"source":"white_light","motor_deg":7,"joint_deg":{}}
        ]}"#;
        let e = read_estimates(text, "e.json", &motor).unwrap();
        assert_eq!(e.laser[0].as_ref().unwrap().joint_deg, [0.0, 1.0, 2.0]);
        let why = e.laser[1].as_ref().unwrap_err();
        assert!(
            why.contains("poses[1]") && why.contains("joint_deg.medial"),
            "{why}"
        );
        assert!(e.white_light.iter().all(Result::is_err));
        assert_eq!(e.problems.len(), 2, "{:?}", e.problems);
        assert!(e.problems[0].contains("sonar") && e.problems[1].contains("motor_deg 7"));
        let e = read_estimates(b"[]", "e.json", &motor)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("e.json:") && e.contains("poses"), "{e}");
    }
}
