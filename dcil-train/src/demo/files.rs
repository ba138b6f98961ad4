//! Demonstration files: CSV (with or without a header naming the state's coordinates), JSON
//! and NumPy `.npy`. Every error names the file and, where it applies, the line.

use std::path::Path;

use super::{Demo, DemoError, DemoErrorKind, MIN_STATES, err};

/// Reads a demonstration from a `.csv`, `.json` or NumPy `.npy` file; `names` are the state's
/// coordinates, which a CSV header may list in any order.
pub fn load<const S: usize>(path: &Path, names: &[&str; S]) -> Result<Demo<S>, DemoError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("csv" | "json" | "npy")) {
        return Err(err(path, None, DemoErrorKind::UnknownFormat));
    }
    let bytes =
        std::fs::read(path).map_err(|e| err(path, None, DemoErrorKind::Io(e.to_string())))?;
    if ext.as_deref() == Some("npy") {
        return parse_npy(path, &bytes);
    }
    let text = String::from_utf8(bytes)
        .map_err(|_| err(path, None, DemoErrorKind::Io("not UTF-8 text".into())))?;
    if ext.as_deref() == Some("csv") {
        parse_csv(path, &text, names)
    } else {
        parse_json(path, &text)
    }
}

/// NumPy `.npy`: a 2-D array of shape (states, S), f32 or f64, C or Fortran order (what
/// `np.save("demo.npy", states)` writes). Errors name the row.
pub fn parse_npy<const S: usize>(path: &Path, bytes: &[u8]) -> Result<Demo<S>, DemoError> {
    let bad = |m: String| err(path, None, DemoErrorKind::Npy(m));
    check_npy_header(bytes).map_err(bad)?;
    let file = npyz::NpyFile::new(bytes).map_err(|e| bad(e.to_string()))?;
    let shape = file.shape().to_vec();
    let strides = file.strides().to_vec();
    let (rows, cols) = match shape[..] {
        [r, c] => (r, c),
        [r] if S == 1 => (r, 1),
        _ => return Err(bad(format!("shape {shape:?}, expected (states, {S})"))),
    };
    if cols != S as u64 {
        return Err(err(
            path,
            None,
            DemoErrorKind::WrongDimension {
                expected: S,
                found: usize::try_from(cols).unwrap_or(usize::MAX),
            },
        ));
    }
    let dtype = file.dtype().descr();
    let flat: Vec<f64> = match file.try_data::<f64>() {
        Ok(r) => r
            .collect::<std::io::Result<Vec<f64>>>()
            .map_err(|e| bad(e.to_string()))?,
        Err(file) => match file.data::<f32>() {
            Ok(r) => r
                .collect::<std::io::Result<Vec<f32>>>()
                .map_err(|e| bad(e.to_string()))?
                .into_iter()
                .map(f64::from)
                .collect(),
            Err(_) => return Err(bad(format!("dtype {dtype}, expected f32 or f64"))),
        },
    };
    let (s0, s1) = (strides[0], strides.get(1).copied().unwrap_or(1));
    let mut states = Vec::new();
    for r in 0..rows {
        let mut st = [0.0f32; S];
        for (c, v) in st.iter_mut().enumerate() {
            let i = usize::try_from(r * s0 + c as u64 * s1).unwrap_or(usize::MAX);
            let x = flat
                .get(i)
                .copied()
                .ok_or_else(|| bad("truncated data".into()))?;
            // An f64 beyond f32's range would become infinite: refused like NaN.
            *v = x as f32;
            if !v.is_finite() {
                return Err(bad(format!("row {}: NaN or infinite value", r + 1)));
            }
        }
        states.push(st);
    }
    check_len(path, states)
}

/// The `.npy` header is the flat dict NumPy writes (`{'descr': …, 'fortran_order': …,
/// 'shape': (…), }`): one pair of braces, at most one pair of parentheses, no brackets. npyz's
/// header parser takes exponential time on nested brackets (a 243-byte file found by fuzzing
/// hung it), so anything else is refused before it sees the header.
fn check_npy_header(bytes: &[u8]) -> Result<(), String> {
    let short = || "truncated header".to_string();
    let rest = bytes
        .strip_prefix(b"\x93NUMPY")
        .ok_or_else(|| "not a .npy file (no \\x93NUMPY magic)".to_string())?;
    let (major, rest) = rest.split_first().ok_or_else(short)?;
    let rest = rest.get(1..).ok_or_else(short)?;
    let (len, rest) = match major {
        1 => (
            usize::from(u16::from_le_bytes([
                *rest.first().ok_or_else(short)?,
                *rest.get(1).ok_or_else(short)?,
            ])),
            rest.get(2..).ok_or_else(short)?,
        ),
        2 | 3 => {
            let w = rest.get(..4).ok_or_else(short)?;
            let n = u32::from_le_bytes([w[0], w[1], w[2], w[3]]);
            (
                usize::try_from(n).unwrap_or(usize::MAX),
                rest.get(4..).ok_or_else(short)?,
            )
        }
        v => return Err(format!("format version {v}, expected 1, 2 or 3")),
    };
    let header = rest.get(..len).ok_or_else(short)?;
    let count = |c: u8| header.iter().filter(|b| **b == c).count();
    let flat = count(b'{') == 1
        && count(b'}') == 1
        && count(b'(') <= 1
        && count(b')') <= 1
        && count(b'[') + count(b']') == 0;
    if flat {
        Ok(())
    } else {
        Err("malformed header (not the flat dict NumPy writes)".into())
    }
}

fn check_len<const S: usize>(path: &Path, states: Vec<[f32; S]>) -> Result<Demo<S>, DemoError> {
    if states.len() < MIN_STATES {
        return Err(err(
            path,
            None,
            DemoErrorKind::TooFewStates {
                found: states.len(),
                min: MIN_STATES,
            },
        ));
    }
    Ok(Demo { states })
}

/// CSV (read with the `csv` crate): one state per record, comma-separated, fields trimmed;
/// blank lines and lines starting with `#` are skipped. A first record with no number in it is
/// a header: each of its columns must be one of `names` (in any order, each once), and the
/// values are read by name. Without a header the columns are `names` in order.
pub fn parse_csv<const S: usize>(
    path: &Path,
    text: &str,
    names: &[&str; S],
) -> Result<Demo<S>, DemoError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    // order[k]: the state coordinate that column k holds.
    let mut order: Vec<usize> = (0..S).collect();
    let mut states = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let record = record.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize);
            err(path, line, DemoErrorKind::Io(e.to_string()))
        })?;
        let line = record.position().map(|p| p.line() as usize);
        if k == 0 && record.iter().all(|f| f.parse::<f32>().is_err()) {
            order = header_order(&record, names)
                .map_err(|e| err(path, line, DemoErrorKind::Header(e)))?;
            continue;
        }
        if record.len() != S {
            return Err(err(
                path,
                line,
                DemoErrorKind::WrongDimension {
                    expected: S,
                    found: record.len(),
                },
            ));
        }
        let mut s = [0.0; S];
        for (field, &coord) in record.iter().zip(&order) {
            let v: f32 = field
                .parse()
                .map_err(|_| err(path, line, DemoErrorKind::NotANumber(field.to_owned())))?;
            if !v.is_finite() {
                return Err(err(path, line, DemoErrorKind::NonFinite));
            }
            s[coord] = v;
        }
        states.push(s);
    }
    check_len(path, states)
}

/// The coordinate each header column names.
fn header_order<const S: usize>(
    header: &csv::StringRecord,
    names: &[&str; S],
) -> Result<Vec<usize>, String> {
    let list = names.join(", ");
    let mut order = Vec::with_capacity(S);
    for col in header {
        let coord = names
            .iter()
            .position(|n| n.eq_ignore_ascii_case(col))
            .ok_or_else(|| format!("column `{col}` is not a state coordinate ({list})"))?;
        if order.contains(&coord) {
            return Err(format!("column `{col}` appears twice"));
        }
        order.push(coord);
    }
    if let Some(missing) = names.iter().enumerate().find(|(i, _)| !order.contains(i)) {
        return Err(format!("no column `{}` (the state is {list})", missing.1));
    }
    Ok(order)
}

/// Line (1-based) on which the `k`-th state of a JSON array of arrays starts.
fn json_row_line(text: &str, k: usize) -> Option<usize> {
    let mut depth = 0usize;
    let mut row = 0usize;
    let mut line = 1;
    let mut in_str = false;
    let mut outer = None;
    for c in text.chars() {
        match c {
            '\n' => line += 1,
            '"' => in_str = !in_str,
            '[' if !in_str => {
                depth += 1;
                if outer.is_none() {
                    outer = Some(depth);
                } else if Some(depth - 1) == outer {
                    if row == k {
                        return Some(line);
                    }
                    row += 1;
                }
            }
            ']' if !in_str => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

/// JSON: an array of states (`[[x, y, θ], …]`), or an object whose `states` (or `obs`) field
/// is one.
pub fn parse_json<const S: usize>(path: &Path, text: &str) -> Result<Demo<S>, DemoError> {
    let v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| err(path, Some(e.line()), DemoErrorKind::Json(e.to_string())))?;
    let rows = match &v {
        serde_json::Value::Array(a) => a,
        serde_json::Value::Object(o) => match o.get("states").or_else(|| o.get("obs")) {
            Some(serde_json::Value::Array(a)) => a,
            _ => {
                return Err(err(
                    path,
                    None,
                    DemoErrorKind::Json(
                        "expected an array of states, or an object with a \"states\" array".into(),
                    ),
                ));
            }
        },
        _ => {
            return Err(err(
                path,
                None,
                DemoErrorKind::Json("expected an array of states".into()),
            ));
        }
    };
    let mut states = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        let line = json_row_line(text, k);
        let serde_json::Value::Array(vals) = row else {
            return Err(err(
                path,
                line,
                DemoErrorKind::Json(format!("state {k} is not an array")),
            ));
        };
        if vals.len() != S {
            return Err(err(
                path,
                line,
                DemoErrorKind::WrongDimension {
                    expected: S,
                    found: vals.len(),
                },
            ));
        }
        let mut s = [0.0; S];
        for (d, v) in s.iter_mut().zip(vals) {
            let x = v
                .as_f64()
                .ok_or_else(|| err(path, line, DemoErrorKind::NotANumber(v.to_string())))?
                as f32;
            if !x.is_finite() {
                return Err(err(path, line, DemoErrorKind::NonFinite));
            }
            *d = x;
        }
        states.push(s);
    }
    check_len(path, states)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::{Demo, DemoErrorKind, MIN_STATES};
    use std::path::PathBuf;

    const NAMES: [&str; 3] = ["x", "y", "theta"];

    /// A .npy file as NumPy writes it (format 1.0): magic, header dict padded to 64 bytes.
    fn npy(descr: &str, fortran: bool, shape: &str, data: &[u8]) -> Vec<u8> {
        let mut h = format!(
            "{{'descr': '{descr}', 'fortran_order': {}, 'shape': {shape}, }}",
            if fortran { "True" } else { "False" }
        );
        while (10 + h.len() + 1) % 64 != 0 {
            h.push(' ');
        }
        h.push('\n');
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend_from_slice(&u16::try_from(h.len()).unwrap().to_le_bytes());
        b.extend_from_slice(h.as_bytes());
        b.extend_from_slice(data);
        b
    }

    #[test]
    fn npy_files_load_in_either_order_and_precision() {
        // Written by NumPy: np.save("rrt1.npy", np.loadtxt(demo --seed 1 CSV)), float64.
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/demos/rrt1.npy");
        let d = load::<3>(&p, &NAMES).unwrap();
        assert_eq!(d.states.len(), 197);
        assert_eq!(d.states[0][..2], [0.6, 0.5]);
        // f32 in Fortran order: columns first.
        let cols: [f32; 6] = [0.0, 1.0, 10.0, 11.0, 0.5, 0.25];
        let data: Vec<u8> = cols.iter().flat_map(|v| v.to_le_bytes()).collect();
        let b = npy("<f4", true, "(2, 3)", &data);
        let d = parse_npy::<3>(Path::new("f.npy"), &b).unwrap();
        assert_eq!(d.states, vec![[0.0, 10.0, 0.5], [1.0, 11.0, 0.25]]);
    }

    #[test]
    fn bad_npy_files_are_refused_with_the_file_and_the_row() {
        let f64s = |v: &[f64]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
        let path = Path::new("bad.npy");
        let e = parse_npy::<3>(
            path,
            &npy(
                "<f8",
                false,
                "(2, 3)",
                &f64s(&[0.0, 0.0, 0.0, 1.0, f64::NAN, 0.0]),
            ),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "bad.npy: invalid .npy demonstration: row 2: NaN or infinite value"
        );
        let e = parse_npy::<3>(path, &npy("<f8", false, "(2, 2)", &f64s(&[0.0; 4]))).unwrap_err();
        assert_eq!(
            e.kind,
            DemoErrorKind::WrongDimension {
                expected: 3,
                found: 2
            }
        );
        let e = parse_npy::<3>(path, &npy("<f8", false, "(6,)", &f64s(&[0.0; 6]))).unwrap_err();
        assert!(e.to_string().contains("shape [6]"), "{e}");
        let e = parse_npy::<3>(path, &npy("<i4", false, "(2, 3)", &[0; 24])).unwrap_err();
        assert!(e.to_string().contains("expected f32 or f64"), "{e}");
        let e = parse_npy::<3>(path, &npy("<f8", false, "(1, 3)", &f64s(&[0.0; 3]))).unwrap_err();
        assert_eq!(
            e.kind,
            DemoErrorKind::TooFewStates {
                found: 1,
                min: MIN_STATES
            }
        );
        let full = npy("<f8", false, "(2, 3)", &f64s(&[0.0; 6]));
        for cut in [0, 5, 20, full.len() - 1] {
            assert!(parse_npy::<3>(path, &full[..cut]).is_err(), "cut at {cut}");
        }
        assert!(parse_npy::<3>(path, b"not a numpy file at all").is_err());
    }

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("dcil-demo-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn csv_and_json_round_trip() {
        let d = Demo::<3> {
            states: vec![[0.6, 0.5, 0.1], [0.7, 0.5, 0.1], [0.8, 0.51, 0.12]],
        };
        let p = write("ok.csv", &d.to_csv(&NAMES));
        assert_eq!(load::<3>(&p, &NAMES).unwrap(), d);
        let j = write(
            "ok.json",
            "[\n  [0.6, 0.5, 0.1],\n  [0.7, 0.5, 0.1],\n  [0.8, 0.51, 0.12]\n]\n",
        );
        assert_eq!(load::<3>(&j, &NAMES).unwrap(), d);
        let o = write(
            "obj.json",
            r#"{"states": [[0.6, 0.5, 0.1], [0.7, 0.5, 0.1], [0.8, 0.51, 0.12]]}"#,
        );
        assert_eq!(load::<3>(&o, &NAMES).unwrap(), d);
    }

    #[test]
    fn bad_files_name_the_file_and_line() {
        let p = write("nan.csv", "x,y,theta\n0.6,0.5,0\n0.7,nan,0\n");
        let e = load::<3>(&p, &NAMES).unwrap_err();
        assert_eq!((e.line, &e.kind), (Some(3), &DemoErrorKind::NonFinite));
        assert!(
            e.to_string().ends_with("nan.csv:3: NaN or infinite value"),
            "{e}"
        );
        let p = write("dim.csv", "0.6,0.5,0\n0.7,0.5\n");
        let e = load::<3>(&p, &NAMES).unwrap_err();
        assert_eq!(
            (e.line, e.kind),
            (
                Some(2),
                DemoErrorKind::WrongDimension {
                    expected: 3,
                    found: 2
                }
            )
        );
        let p = write("short.csv", "x,y,theta\n0.6,0.5,0\n");
        assert_eq!(
            load::<3>(&p, &NAMES).unwrap_err().kind,
            DemoErrorKind::TooFewStates { found: 1, min: 2 }
        );
        let p = write("word.csv", "0.6,0.5,0\n0.7,abc,0\n");
        assert_eq!(
            load::<3>(&p, &NAMES).unwrap_err().kind,
            DemoErrorKind::NotANumber("abc".into())
        );
        let j = write("dim.json", "[\n  [0.6, 0.5, 0.1],\n  [0.7, 0.5]\n]");
        let e = load::<3>(&j, &NAMES).unwrap_err();
        assert_eq!(
            (e.line, e.kind),
            (
                Some(3),
                DemoErrorKind::WrongDimension {
                    expected: 3,
                    found: 2
                }
            )
        );
        let j = write("broken.json", "[\n  [0.6, 0.5, 0.1],\n  [0.7, NaN, 0.1]\n]");
        let e = load::<3>(&j, &NAMES).unwrap_err();
        assert_eq!(e.line, Some(3));
        assert!(matches!(e.kind, DemoErrorKind::Json(_)));
        let x = write("demo.txt", "1,2,3\n");
        assert_eq!(
            load::<3>(&x, &NAMES).unwrap_err().kind,
            DemoErrorKind::UnknownFormat
        );
        let missing = std::env::temp_dir().join("dcil-no-such-file.csv");
        assert!(matches!(
            load::<3>(&missing, &NAMES).unwrap_err().kind,
            DemoErrorKind::Io(_)
        ));
    }

    #[test]
    fn a_csv_header_is_read_by_name() {
        let p = write("swapped.csv", "y,x,theta\n0.5,0.6,0.1\n0.5,0.7,0.1\n");
        let d = load::<3>(&p, &NAMES).unwrap();
        assert_eq!(d.states[0], [0.6, 0.5, 0.1]);
        let p = write("odd.csv", "x,y,heading\n0.6,0.5,0.1\n0.7,0.5,0.1\n");
        let e = load::<3>(&p, &NAMES).unwrap_err();
        assert_eq!(e.line, Some(1));
        assert!(e.to_string().contains("column `heading`"), "{e}");
        let p = write("twice.csv", "x,x,theta\n0.6,0.5,0.1\n0.7,0.5,0.1\n");
        assert!(
            load::<3>(&p, &NAMES)
                .unwrap_err()
                .to_string()
                .contains("twice")
        );
        let p = write("short.csv", "x,y\n0.6,0.5\n0.7,0.5\n");
        assert!(
            load::<3>(&p, &NAMES)
                .unwrap_err()
                .to_string()
                .contains("no column `theta`")
        );
        let p = write("blank.csv", "# a comment\n\n0.6,0.5,0.1\n\n0.7,0.5,0.1\n");
        assert_eq!(load::<3>(&p, &NAMES).unwrap().states.len(), 2);
    }

    #[test]
    fn a_npy_header_with_nested_brackets_is_refused_at_once() {
        // Found by `cargo fuzz run demo_files`: this header hung npyz's parser.
        let mut b =
            b"\x93NUMPY\x01\x00\x76\x00{'descr': '<f8', 'fortran_order': False, 'shape': (159,  "
                .to_vec();
        b.extend(std::iter::repeat_n(b'[', 60));
        b.extend_from_slice(b" ), }");
        b.resize(10 + 0x76, b' ');
        let t = std::time::Instant::now();
        let e = parse_npy::<3>(Path::new("slow.npy"), &b).unwrap_err();
        assert!(e.to_string().contains("malformed header"), "{e}");
        assert!(t.elapsed().as_secs() < 1);
    }
}
