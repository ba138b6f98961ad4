//! Demonstrations: state-only trajectories, made by a seeded kinodynamic RRT or read from files.
//!
//! A demonstration is a list of states, one per substep of the dynamics (as the reference's
//! demos: 0.1 apart at speed 0.5), starting at the maze's start.

use std::fmt;
use std::path::{Path, PathBuf};

use dcil_core::maze;
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::rng::{below, uniform_f32};

/// A state-only demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo<const S: usize> {
    /// The states, in time order (at least two).
    pub states: Vec<[f32; S]>,
}

impl<const S: usize> Demo<S> {
    /// Arc length of the first two coordinates (the maze's (x, y)).
    pub fn arc_length_xy(&self) -> f32 {
        self.states
            .windows(2)
            .map(|w| {
                libm::hypotf(
                    w[1][0] - w[0][0],
                    w[1].get(1).copied().unwrap_or(0.0) - w[0].get(1).copied().unwrap_or(0.0),
                )
            })
            .sum()
    }

    /// Writes the demonstration as CSV with a header.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        let names: Vec<String> = (0..S)
            .map(|i| {
                ["x", "y", "theta"]
                    .get(i)
                    .map_or(format!("s{i}"), |n| (*n).to_owned())
            })
            .collect();
        out.push_str(&names.join(","));
        out.push('\n');
        for s in &self.states {
            let row: Vec<String> = s.iter().map(|v| format!("{v:?}")).collect();
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }
}

/// What is wrong with a demonstration file.
#[derive(Debug, Clone, PartialEq)]
pub enum DemoErrorKind {
    /// The file could not be read.
    Io(String),
    /// A value is not a number.
    NotANumber(String),
    /// A value is NaN or infinite.
    NonFinite,
    /// A state has the wrong number of values.
    WrongDimension {
        /// Values a state needs.
        expected: usize,
        /// Values found.
        found: usize,
    },
    /// Fewer states than a demonstration needs.
    TooFewStates {
        /// States found.
        found: usize,
        /// States needed.
        min: usize,
    },
    /// The JSON is malformed or has the wrong shape.
    Json(String),
    /// The `.npy` file is not a 2-D array of f32 or f64 (or a value in it is bad).
    Npy(String),
    /// The file extension is not `.csv`, `.json` or `.npy`.
    UnknownFormat,
}

/// A refused demonstration file, naming the file and (where it applies) the line.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line number, when the problem is on one line.
    pub line: Option<usize>,
    /// The problem.
    pub kind: DemoErrorKind,
}

impl fmt::Display for DemoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        match &self.kind {
            DemoErrorKind::Io(e) => write!(f, ": cannot read: {e}"),
            DemoErrorKind::NotANumber(v) => write!(f, ": '{v}' is not a number"),
            DemoErrorKind::NonFinite => write!(f, ": NaN or infinite value"),
            DemoErrorKind::WrongDimension { expected, found } => {
                write!(f, ": a state has {found} values, expected {expected}")
            }
            DemoErrorKind::TooFewStates { found, min } => {
                write!(f, ": {found} states, a demonstration needs at least {min}")
            }
            DemoErrorKind::Json(e) => write!(f, ": invalid JSON: {e}"),
            DemoErrorKind::Npy(e) => write!(f, ": invalid .npy demonstration: {e}"),
            DemoErrorKind::UnknownFormat => {
                write!(
                    f,
                    ": unknown demonstration format (use .csv, .json or .npy)"
                )
            }
        }
    }
}

impl std::error::Error for DemoError {}

/// Fewest states a demonstration may have.
pub const MIN_STATES: usize = 2;

fn err(path: &Path, line: Option<usize>, kind: DemoErrorKind) -> DemoError {
    DemoError {
        path: path.to_path_buf(),
        line,
        kind,
    }
}

/// Reads a demonstration from a `.csv`, `.json` or NumPy `.npy` file.
pub fn load<const S: usize>(path: &Path) -> Result<Demo<S>, DemoError> {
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
        parse_csv(path, &text)
    } else {
        parse_json(path, &text)
    }
}

/// NumPy `.npy`: a 2-D array of shape (states, S), f32 or f64, C or Fortran order (what
/// `np.save("demo.npy", states)` writes). Errors name the row.
pub fn parse_npy<const S: usize>(path: &Path, bytes: &[u8]) -> Result<Demo<S>, DemoError> {
    let bad = |m: String| err(path, None, DemoErrorKind::Npy(m));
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

/// CSV: one state per line, comma-separated; blank lines and lines starting with `#` are
/// skipped; a first line that is not numeric is a header.
pub fn parse_csv<const S: usize>(path: &Path, text: &str) -> Result<Demo<S>, DemoError> {
    let mut states = Vec::new();
    let mut first = true;
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = t.split(',').map(str::trim).collect();
        let numeric: Vec<Option<f32>> = fields.iter().map(|f| f.parse::<f32>().ok()).collect();
        if first && numeric.iter().all(Option::is_none) {
            first = false;
            continue;
        }
        first = false;
        if fields.len() != S {
            return Err(err(
                path,
                Some(line_no),
                DemoErrorKind::WrongDimension {
                    expected: S,
                    found: fields.len(),
                },
            ));
        }
        let mut s = [0.0; S];
        for ((d, f), v) in s.iter_mut().zip(&fields).zip(&numeric) {
            let v = v.ok_or_else(|| {
                err(
                    path,
                    Some(line_no),
                    DemoErrorKind::NotANumber((*f).to_owned()),
                )
            })?;
            if !v.is_finite() {
                return Err(err(path, Some(line_no), DemoErrorKind::NonFinite));
            }
            *d = v;
        }
        states.push(s);
    }
    check_len(path, states)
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

/// Settings of the kinodynamic RRT.
#[derive(Debug, Clone, PartialEq)]
pub struct RrtConfig {
    /// Give up after this many tree nodes.
    pub max_nodes: usize,
    /// Probability of sampling inside the goal zone.
    pub goal_bias: f32,
    /// Substeps per tree edge (one constant steering each).
    pub edge_substeps: usize,
    /// Steering values tried for every extension.
    pub steering: Vec<f32>,
    /// Least distance from every state to every wall. Demonstrations that hug a wall put skill
    /// goals where the car easily touches it, and a car that touches a wall stays stuck.
    pub clearance: f32,
}

impl Default for RrtConfig {
    fn default() -> Self {
        Self {
            max_nodes: 200_000,
            goal_bias: 0.05,
            edge_substeps: 4,
            steering: vec![-1.0, -0.5, 0.0, 0.5, 1.0],
            clearance: 0.2,
        }
    }
}

/// The RRT found no path within its node budget.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RrtFailed {
    /// Nodes grown.
    pub nodes: usize,
}

impl fmt::Display for RrtFailed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "RRT found no path to the last zone within {} nodes",
            self.nodes
        )
    }
}

impl std::error::Error for RrtFailed {}

struct Node {
    state: [f32; 3],
    parent: usize,
}

/// A uniform grid over the maze for nearest-node queries.
struct Grid {
    cells: Vec<Vec<usize>>,
}

const GRID: usize = 25;

impl Grid {
    fn cell(x: f32, y: f32) -> (usize, usize) {
        let c =
            |v: f32| ((v / maze::SIZE * GRID as f32) as isize).clamp(0, GRID as isize - 1) as usize;
        (c(x), c(y))
    }
    fn insert(&mut self, i: usize, s: &[f32; 3]) {
        let (cx, cy) = Self::cell(s[0], s[1]);
        self.cells[cy * GRID + cx].push(i);
    }
    fn nearest(&self, nodes: &[Node], p: [f32; 2]) -> usize {
        let (cx, cy) = Self::cell(p[0], p[1]);
        let cell_w = maze::SIZE / GRID as f32;
        let mut best = (f32::INFINITY, 0usize);
        for r in 0..GRID as isize {
            // Every node outside ring r is at least (r − 1)·cell_w away.
            if best.0.is_finite() && (r as f32 - 1.0) * cell_w > best.0.sqrt() {
                break;
            }
            for dy in -r..=r {
                for dx in -r..=r {
                    if dx.abs() != r && dy.abs() != r {
                        continue;
                    }
                    let (x, y) = (cx as isize + dx, cy as isize + dy);
                    if x < 0 || y < 0 || x >= GRID as isize || y >= GRID as isize {
                        continue;
                    }
                    for &i in &self.cells[y as usize * GRID + x as usize] {
                        let s = &nodes[i].state;
                        let d = (s[0] - p[0]).powi(2) + (s[1] - p[1]).powi(2);
                        if d < best.0 || (d == best.0 && i < best.1) {
                            best = (d, i);
                        }
                    }
                }
            }
        }
        best.1
    }
}

/// A demonstration through the maze by a kinodynamic RRT over the car's substep dynamics:
/// from (0.6, 0.5) with a seeded heading in [−0.19, 0.17] (the reference demos' range) to the
/// first node in the last zone, every substep collision-free, recorded one state per substep.
pub fn rrt_maze_demo(seed: u64, cfg: &RrtConfig) -> Result<Demo<3>, RrtFailed> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0xD1C1_0000_0000_0000);
    let th0 = -0.19 + 0.36 * uniform_f32(&mut rng);
    let start = [maze::START_XY[0], maze::START_XY[1], th0];
    // Each node stores the state at the end of its edge; edges are re-simulated to record.
    let mut nodes = vec![Node {
        state: start,
        parent: usize::MAX,
    }];
    let mut steer_of = vec![0.0f32];
    let mut grid = Grid {
        cells: vec![Vec::new(); GRID * GRID],
    };
    grid.insert(0, &start);
    while nodes.len() < cfg.max_nodes {
        let p = if uniform_f32(&mut rng) < cfg.goal_bias {
            [4.0 + uniform_f32(&mut rng), 4.0 + uniform_f32(&mut rng)]
        } else {
            [
                maze::SIZE * uniform_f32(&mut rng),
                maze::SIZE * uniform_f32(&mut rng),
            ]
        };
        let near = grid.nearest(&nodes, p);
        // Try the steering values in a seeded order; keep the collision-free end nearest p.
        let k0 = below(&mut rng, cfg.steering.len());
        let mut best: Option<(f32, [f32; 3], f32)> = None;
        for j in 0..cfg.steering.len() {
            let a = cfg.steering[(k0 + j) % cfg.steering.len()];
            let mut s = nodes[near].state;
            let clear = |s: &[f32; 3]| maze::wall_distance(s[0], s[1]) >= cfg.clearance;
            if (0..cfg.edge_substeps).all(|_| maze::substep(&mut s, a) && clear(&s)) {
                let d = (s[0] - p[0]).powi(2) + (s[1] - p[1]).powi(2);
                if best.is_none_or(|b| d < b.0) {
                    best = Some((d, s, a));
                }
            }
        }
        let Some((_, s, a)) = best else { continue };
        let i = nodes.len();
        nodes.push(Node {
            state: s,
            parent: near,
        });
        steer_of.push(a);
        grid.insert(i, &s);
        if maze::zone(s[0], s[1]) == maze::LAST_ZONE {
            let mut chain = vec![i];
            while let Some(&last) = chain.last() {
                if nodes[last].parent == usize::MAX {
                    break;
                }
                chain.push(nodes[last].parent);
            }
            chain.reverse();
            let mut states = vec![start];
            for w in chain.windows(2) {
                let mut s = nodes[w[0]].state;
                for _ in 0..cfg.edge_substeps {
                    maze::substep(&mut s, steer_of[w[1]]);
                    states.push(s);
                }
            }
            return Ok(Demo { states });
        }
    }
    Err(RrtFailed { nodes: nodes.len() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rrt_reaches_the_last_zone_collision_free_and_is_seeded() {
        let d = rrt_maze_demo(1, &RrtConfig::default()).unwrap();
        let last = d.states.last().unwrap();
        assert_eq!(maze::zone(last[0], last[1]), maze::LAST_ZONE);
        assert_eq!(d.states[0][..2], maze::START_XY);
        for w in d.states.windows(2) {
            let step = libm::hypotf(w[1][0] - w[0][0], w[1][1] - w[0][1]);
            assert!((step - 0.1).abs() < 1e-5, "states are one substep apart");
            let mut s = w[0];
            // Some steering reproduces the next state: the demo follows the dynamics.
            let ok = [-1.0, -0.5, 0.0, 0.5, 1.0].iter().any(|a| {
                s = w[0];
                maze::substep(&mut s, *a) && s == w[1]
            });
            assert!(ok, "{:?} -> {:?}", w[0], w[1]);
        }
        assert_eq!(rrt_maze_demo(1, &RrtConfig::default()).unwrap(), d);
        assert_ne!(rrt_maze_demo(2, &RrtConfig::default()).unwrap(), d);
    }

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
        let d = load::<3>(&p).unwrap();
        assert_eq!(d, rrt_maze_demo(1, &RrtConfig::default()).unwrap());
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
        let p = write("ok.csv", &d.to_csv());
        assert_eq!(load::<3>(&p).unwrap(), d);
        let j = write(
            "ok.json",
            "[\n  [0.6, 0.5, 0.1],\n  [0.7, 0.5, 0.1],\n  [0.8, 0.51, 0.12]\n]\n",
        );
        assert_eq!(load::<3>(&j).unwrap(), d);
        let o = write(
            "obj.json",
            r#"{"states": [[0.6, 0.5, 0.1], [0.7, 0.5, 0.1], [0.8, 0.51, 0.12]]}"#,
        );
        assert_eq!(load::<3>(&o).unwrap(), d);
    }

    #[test]
    fn bad_files_name_the_file_and_line() {
        let p = write("nan.csv", "x,y,theta\n0.6,0.5,0\n0.7,nan,0\n");
        let e = load::<3>(&p).unwrap_err();
        assert_eq!((e.line, &e.kind), (Some(3), &DemoErrorKind::NonFinite));
        assert!(
            e.to_string().ends_with("nan.csv:3: NaN or infinite value"),
            "{e}"
        );
        let p = write("dim.csv", "0.6,0.5,0\n0.7,0.5\n");
        let e = load::<3>(&p).unwrap_err();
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
            load::<3>(&p).unwrap_err().kind,
            DemoErrorKind::TooFewStates { found: 1, min: 2 }
        );
        let p = write("word.csv", "0.6,0.5,0\n0.7,abc,0\n");
        assert_eq!(
            load::<3>(&p).unwrap_err().kind,
            DemoErrorKind::NotANumber("abc".into())
        );
        let j = write("dim.json", "[\n  [0.6, 0.5, 0.1],\n  [0.7, 0.5]\n]");
        let e = load::<3>(&j).unwrap_err();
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
        let e = load::<3>(&j).unwrap_err();
        assert_eq!(e.line, Some(3));
        assert!(matches!(e.kind, DemoErrorKind::Json(_)));
        let x = write("demo.txt", "1,2,3\n");
        assert_eq!(
            load::<3>(&x).unwrap_err().kind,
            DemoErrorKind::UnknownFormat
        );
        let missing = std::env::temp_dir().join("dcil-no-such-file.csv");
        assert!(matches!(
            load::<3>(&missing).unwrap_err().kind,
            DemoErrorKind::Io(_)
        ));
    }
}
