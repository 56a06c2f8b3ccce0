//! The loader as a user meets it: one test per fault of a model file (file, line, field,
//! message), the warnings, and a bounded mutation fuzz that no input can make panic.

use super::*;
use crate::algo::Data;

const LIN2010: &str = BUILTIN[0].1;

/// lin2010's text with `from` replaced by `to` (once, and `from` must be there).
fn edited(from: &str, to: &str) -> String {
    assert!(LIN2010.contains(from), "lin2010.toml has no {from:?}");
    LIN2010.replacen(from, to, 1)
}

/// The 1-based line of the first line of lin2010 (as edited) that contains `needle`.
fn line_with(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap_or_else(|| panic!("no line with {needle:?}")) + 1
}

/// The 1-based line of the `k`-th (1-based) line that is exactly `line`.
fn nth_line(text: &str, line: &str, k: usize) -> usize {
    text.lines().enumerate().filter(|(_, l)| *l == line).nth(k - 1).expect("no such line").0 + 1
}

/// Load and expect a model error: `(line, field, message)`, with the one-line form checked.
fn fault(text: &str) -> (Option<usize>, String, String) {
    let e = load_str(text, "arm.toml").expect_err("the file should not load");
    let shown = e.to_string();
    assert!(!shown.contains('\n'), "one line: {shown}");
    assert!(shown.starts_with("arm.toml"), "names the file: {shown}");
    match e {
        Error::Model { line, field, message, .. } => {
            if field.contains('.') {
                assert!(!message.contains(&field), "the message repeats the field: {shown}");
            }
            (line, field, message)
        }
        other => panic!("expected a model error, got {other:?}"),
    }
}

/// Check a fault at the line containing `at`, for `field`, with `words` in the message.
fn expect(text: &str, at: &str, field: &str, words: &str) {
    let (line, f, m) = fault(text);
    assert_eq!(f, field, "field, for message {m:?}");
    assert!(m.contains(words), "{m:?} should say {words:?}");
    assert_eq!(line, Some(line_with(text, at)), "line of {field} ({m})");
}

#[test]
fn lin2010_loads_without_warnings() {
    let m = load_str(LIN2010, "lin2010.toml").unwrap();
    assert_eq!(m.dof(), 3);
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
}

#[test]
fn malformed_toml() {
    let t = edited("name = \"lin2010\"", "name = \"lin2010");
    let (line, field, _) = fault(&t);
    assert_eq!(line, Some(line_with(&t, "name = \"lin2010")));
    assert_eq!(field, "model.name");
    let t = edited("[tool]", "[tool");
    assert_eq!(fault(&t).0, Some(line_with(&t, "[tool")));
}

#[test]
fn unknown_key_suggests_the_nearest() {
    expect(&edited("mass = 2.74", "mas = 2.74"), "mas = 2.74", "link[1].mas", "did you mean `mass`?");
    let t = edited("diameter = 0.06", "diamter = 0.06");
    expect(&t, "diamter", "link[2].cylinders[1].diamter", "did you mean `diameter`?");
    expect(&edited("[fluid]", "[fluids]"), "[fluids]", "fluids", "did you mean `fluid`?");
    expect(&edited("[[link]]", "[[links]]"), "[[links]]", "links[1]", "did you mean `link`?");
    // nothing near: the known keys are listed
    let (_, _, m) = fault(&edited("kinematic_viscosity", "zzzzzzzz"));
    assert!(m.contains("known keys: preset, density"), "{m}");
}

#[test]
fn missing_required_key() {
    let t = edited("mass = 0.66\n", "");
    let (line, field, m) = fault(&t);
    assert_eq!((field.as_str(), m.as_str()), ("link[2].mass", "required, but missing"));
    assert_eq!(line, Some(nth_line(&t, "[[link]]", 2)), "a missing key points at its table");
    let t = edited("inertia = [[0.004", "# [[0.004");
    let (line, field, m) = fault(&t);
    assert_eq!((field.as_str(), m.as_str()), ("link[3].inertia", "required, but missing"));
    assert_eq!(line, Some(nth_line(&t, "[[link]]", 3)));
    let (line, field, _) = fault("");
    assert_eq!((line, field.as_str()), (Some(1), "model"));
}

#[test]
fn wrong_type_or_length() {
    expect(
        &edited("mass = 2.74", "mass = \"heavy\""),
        "heavy",
        "link[1].mass",
        "expected a number, got the string \"heavy\"",
    );
    expect(
        &edited("com = [0.24, 0.0, 0.0]", "com = [0.24, 0.0]"),
        "com = [0.24, 0.0]",
        "link[1].com",
        "length 3, got 2",
    );
    expect(&edited("gravity = 9.8", "gravity = \"down\""), "gravity", "model.gravity", "expected a number");
    expect(&edited("cd = 1.2", "cd = \"high\""), "\"high\"", "link[1].cylinders[1].cd", "expected a number or \"dnv\"");
    let t = edited("[[0.001, 0.0, 0.0], [0.0, 0.0003, 0.0], [0.0, 0.0, 0.001]]", "0.001");
    expect(&t, "inertia = 0.001", "link[2].inertia", "expected an array of length 3, got the number 0.001");
}

#[test]
fn non_finite_numbers() {
    expect(&edited("mass = 2.74", "mass = nan"), "mass = nan", "link[1].mass", "must be finite");
    expect(&edited("com = [0.0, -0.1, 0.0]", "com = [0.0, -inf, 0.0]"), "-inf", "link[2].com", "must be finite");
    expect(&edited("d = 0.21", "d = inf"), "d = inf", "tool.d", "must be finite");
    let t = edited("current = [0.0, 0.0, 0.0]", "current = [nan, 0.0, 0.0]");
    expect(&t, "current = [nan", "fluid.current", "must be finite");
}

#[test]
fn zero_or_negative_mass_diameter_length() {
    expect(&edited("mass = 0.7", "mass = 0.0"), "mass = 0.0", "link[3].mass", "must be positive, got 0");
    expect(&edited("mass = 5.0", "mass = -5.0"), "mass = -5.0", "payload.mass", "must be positive");
    let t = edited("diameter = 0.05", "diameter = -0.05");
    expect(&t, "diameter = -0.05", "link[3].cylinders[1].diameter", "must be positive");
    let t = edited("to = [0.0, 0.0, 0.21]", "to = [0.0, 0.0, 0.0]");
    expect(&t, "to = [0.0, 0.0, 0.0]", "link[3].cylinders[1].to", "zero length");
}

#[test]
fn inertia_must_be_physical() {
    let i1 = "[[0.008, -0.003, 0.0], [-0.003, 0.017, 0.0], [0.0, 0.0, 0.022]]";
    let t = edited(i1, "[[0.008, -0.003, 0.0], [-0.002, 0.017, 0.0], [0.0, 0.0, 0.022]]");
    expect(&t, "[-0.002", "link[1].inertia", "must be symmetric");
    let t = edited(i1, "[[0.008, -0.003, 0.0], [-0.003, -0.017, 0.0], [0.0, 0.0, 0.022]]");
    expect(&t, "-0.017", "link[1].inertia", "must be positive definite");
    expect(
        &edited(i1, "[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]"),
        "[[0.0, 0.0",
        "link[1].inertia",
        "positive definite",
    );
    let t = edited(i1, "[[0.008, 0.0, 0.0], [0.0, 0.017, 0.0], [0.0, 0.0, 0.03]]");
    expect(&t, "0.03]]", "link[1].inertia", "triangle inequality");
    // a valid tensor given in extreme units still loads (the check works on I / max|I|)
    assert!(load_str(&edited(i1, "[[1e-300, 0, 0], [0, 1e-300, 0], [0, 0, 1e-300]]"), "x").is_ok());
}

#[test]
fn zero_length_cylinder_and_no_links() {
    let t = edited("to = [0.24, 0.0, 0.0], diameter", "to = [0.0, 0.0, 0.0], diameter");
    expect(&t, "to = [0.0, 0.0, 0.0], diameter", "link[1].cylinders[1].to", "zero length");
    let head = LIN2010.split("[[link]]").next().unwrap();
    let (line, field, m) = fault(head);
    assert_eq!((line, field.as_str()), (None, "link"), "no line holds what is absent");
    assert!(m.contains("no links"), "{m}");
}

#[test]
fn a_row_of_neither_convention() {
    let t = edited("d = 0.11", "d = 0.11\norigin = [0.0, 0.0, 0.0]");
    expect(&t, "origin", "link[2].origin", "mixes the two conventions");
    let t = edited("d = 0.11", "d = 0.11\naxis = [1.0, 0.0, 0.0]");
    expect(&t, "axis", "link[2].axis", "convention \"general\"");
    let t = edited("convention = \"mdh\"", "convention = \"general\"");
    expect(&t, "a = 0.0", "link[1].a", "D-H conventions");
    expect(
        &edited("convention = \"mdh\"", "convention = \"DH\""),
        "convention",
        "model.convention",
        "unknown convention \"DH\"",
    );
    expect(&edited("d = 0.21", "d = 0.21\nrpy = [0.0, 0.0, 0.0]"), "rpy", "tool.rpy", "mixes");
    expect(&edited("joint = \"revolute\"", "joint = \"ball\""), "ball", "link[1].joint", "unknown joint type");
}

#[test]
fn fluid_density_must_be_positive() {
    expect(&edited("density = 1025.0", "density = -1025.0"), "density", "fluid.density", "must be positive");
    expect(&edited("density = 1025.0", "density = 0.0"), "density", "fluid.density", "must be positive");
    let t = edited("kinematic_viscosity = 1.19e-6", "kinematic_viscosity = 0");
    expect(&t, "kinematic_viscosity", "fluid.kinematic_viscosity", "must be positive");
}

#[test]
fn conflicting_units() {
    let t = edited("alpha_deg = 90.0", "alpha_deg = 90.0\nalpha = 1.5708");
    expect(&t, "alpha = 1.5708", "link[2].alpha", "conflicting units: `alpha_deg`");
    expect(
        &edited("alpha_deg = 0.0\nd = 0.21", "alpha_deg = 0.0\nalpha = 0.0\nd = 0.21"),
        "alpha = 0.0",
        "tool.alpha",
        "conflicting",
    );
}

#[test]
fn duplicate_keys_and_names() {
    expect(&edited("mass = 2.74", "mass = 2.74\nmass = 3.0"), "mass = 3.0", "link[1].mass", "duplicate key");
    let t = edited("name = \"elbow\"", "name = \"shoulder\"");
    let (line, field, m) = fault(&t);
    assert_eq!((field.as_str(), m.as_str()), ("link[2].name", "\"shoulder\" is already the name of link[1]"));
    assert_eq!(line, Some(nth_line(&t, "name = \"shoulder\"", 2)));
}

#[test]
fn overflowing_values_are_refused() {
    let t = edited("mass = 2.74\ncom = [0.24, 0.0, 0.0]", "mass = 1e308\ncom = [1e300, 0.0, 0.0]");
    let (_, field, m) = fault(&t);
    // (refused by its magnitude before anything is built: the first such value, named)
    assert_eq!(field, "link[1].mass");
    assert!(m.contains("is beyond"), "{m}");
}

#[test]
fn unreadable_sources_name_the_file() {
    let e = load("lin2011").unwrap_err().to_string();
    assert_eq!(e, "lin2011: no such file, and not a built-in model (built-in: lin2010, alpha5, oberon7, bluerov2_alpha5, rexrov_oberon7; did you mean `lin2010`?)");
    let e = load("no/such/arm.toml").unwrap_err().to_string();
    assert!(e.starts_with("no/such/arm.toml: cannot read: "), "{e}");
    let dir = std::env::temp_dir();
    let e = load(dir.to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("cannot read") && e.contains("is a folder, not a model file"), "{e}");
    assert_eq!(load("lin2010").unwrap().dof(), 3);
}

/// Warnings: `(file:line: field: message)` strings.
fn warnings(text: &str) -> Vec<String> {
    load_str(text, "arm.toml").expect("loads with warnings").warnings
}

#[test]
fn centre_of_mass_or_buoyancy_far_outside_warns() {
    let t = edited("com = [0.24, 0.0, 0.0]", "com = [2.4, 0.0, 0.0]");
    let w = warnings(&t);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].starts_with(&format!("arm.toml:{}: link[1].com: ", line_with(&t, "com = [2.4"))), "{}", w[0]);
    assert!(w[0].contains("outside the link's cylinders"), "{}", w[0]);
    let t = edited("mass = 0.66", "mass = 0.66\ncob = [0.0, 3.0, 0.0]");
    let w = warnings(&t);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("link[2].cob: "), "{}", w[0]);
    // inside or just beside the geometry: no warning
    assert!(warnings(&edited("com = [0.24, 0.0, 0.0]", "com = [0.24, 0.05, 0.0]")).is_empty());
}

#[test]
fn coefficients_out_of_range_warn() {
    let t = edited("cd = 1.2, ca = 1.0 }", "cd = 7.0, ca = 3.5 }");
    let w = warnings(&t);
    assert_eq!(w.len(), 2, "{w:?}");
    let line = line_with(&t, "cd = 7.0");
    assert!(w[0].starts_with(&format!("arm.toml:{line}: link[1].cylinders[1].cd: 7 is outside")), "{}", w[0]);
    assert!(w[1].starts_with(&format!("arm.toml:{line}: link[1].cylinders[1].ca: 3.5 is outside")), "{}", w[1]);
    expect(&edited("cd = 1.2", "cd = -1.2"), "cd = -1.2", "link[1].cylinders[1].cd", "must not be negative");
}

#[test]
fn unit_mistakes_warn() {
    let w = warnings(&edited("density = 1025.0", "density = 1.025"));
    assert!(w.len() == 1 && w[0].contains("fluid.density: 1.025 kg/m³ is not a liquid's density"), "{w:?}");
    let w = warnings(&edited("mass = 2.74", "mass = 2740.0"));
    assert!(w.len() == 1 && w[0].contains("link[1].mass: ") && w[0].contains("check the units"), "{w:?}");
}

/// A small deterministic generator (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.below(xs.len())]
    }
}

/// Values that break loaders: non-finite, huge, tiny, negative, wrong types and shapes.
const NASTY: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "0",
    "-0.0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "1e400",
    "99999999999999999999",
    "0x7f",
    "1_000",
    "\"x\"",
    "\"dnv\"",
    "true",
    "[]",
    "[1, 2]",
    "[1, 2, 3]",
    "[1e308, 1e308, 1e308]",
    "{}",
    "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]",
    "[[0, 0, 0], [0, 0, 0], [0, 0, 0]]",
    "[[1, 2, 3], [4, 5, 6], [7, 8, 9]]",
    "1979-05-27",
    "\"general\"",
    "\"prismatic\"",
];

/// Keys of the schema, to swap one for another.
const KEYS: &[&str] = &[
    "name",
    "convention",
    "gravity",
    "density",
    "kinematic_viscosity",
    "current",
    "preset",
    "joint",
    "joint_name",
    "a",
    "alpha",
    "alpha_deg",
    "d",
    "theta",
    "theta_deg",
    "origin",
    "rpy",
    "rpy_deg",
    "axis",
    "mass",
    "com",
    "inertia",
    "cylinders",
    "lumped",
    "volume",
    "cob",
    "from",
    "to",
    "diameter",
    "cd",
    "ca",
    "cf",
    "mas",
    "x",
];

const HEADERS: &[&str] =
    &["[model]", "[fluid]", "[[link]]", "[link]", "[tool]", "[payload]", "[[tool]]", "[model.x]", ""];

const CHARS: &[&str] =
    &["[", "]", "{", "}", "\"", "'", "=", ",", "\n", "#", ".", "-", "é", "\u{0}", "\\", " ", "\t", "1"];

/// Byte offsets of the starts of numbers in `text` (outside comments, roughly).
fn number_starts(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = vec![];
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit() || b[i] == b'-')
            && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_');
        if starts {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || matches!(b[j], b'.' | b'e' | b'E' | b'-' | b'+' | b'_')) {
                j += 1;
            }
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// A char boundary at or before `i`.
fn boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// One random edit of a model file's text.
fn mutate(rng: &mut Rng, text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let n = lines.len().max(1);
    let join = |ls: Vec<&str>| ls.join("\n") + "\n";
    match rng.below(10) {
        // a number becomes a nasty value
        0 | 1 => {
            let nums = number_starts(text);
            if nums.is_empty() {
                return text.to_string();
            }
            let (s, e) = nums[rng.below(nums.len())];
            format!("{}{}{}", &text[..s], rng.pick(NASTY), &text[e..])
        }
        // a line deleted, duplicated, or two swapped
        2 => {
            let mut ls = lines.clone();
            if !ls.is_empty() {
                ls.remove(rng.below(ls.len()));
            }
            join(ls)
        }
        3 => {
            let mut ls = lines.clone();
            let k = rng.below(n);
            if let Some(l) = lines.get(k) {
                ls.insert(rng.below(n), l);
            }
            join(ls)
        }
        4 => {
            let mut ls = lines.clone();
            if ls.len() > 1 {
                let (i, j) = (rng.below(ls.len()), rng.below(ls.len()));
                ls.swap(i, j);
            }
            join(ls)
        }
        // a key renamed to another key of the schema
        5 => {
            let k = rng.below(n);
            let mut ls: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            if let Some(l) = ls.get_mut(k) {
                if let Some((_, v)) = l.split_once('=') {
                    *l = format!("{} ={v}", rng.pick(KEYS));
                }
            }
            ls.join("\n") + "\n"
        }
        // a table header swapped, or a new key = value line
        6 => {
            let mut ls: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            let k = rng.below(n);
            if rng.below(2) == 0 {
                ls.insert(k, rng.pick(HEADERS).to_string());
            } else {
                ls.insert(k, format!("{} = {}", rng.pick(KEYS), rng.pick(NASTY)));
            }
            ls.join("\n") + "\n"
        }
        // cut short
        7 => text[..boundary(text, rng.below(text.len() + 1))].to_string(),
        // a character inserted or deleted
        8 => {
            let i = boundary(text, rng.below(text.len() + 1));
            format!("{}{}{}", &text[..i], rng.pick(CHARS), &text[i..])
        }
        _ => {
            let i = boundary(text, rng.below(text.len()));
            let j = boundary(text, i + 1 + rng.below(4));
            if j <= i {
                return text.to_string();
            }
            format!("{}{}", &text[..i], &text[j..])
        }
    }
}

/// The same arm in the other two conventions, so that every branch of the loader is fed.
fn seeds() -> Vec<String> {
    let dh = LIN2010.replace("convention = \"mdh\"", "convention = \"dh\"");
    let general = "[model]\nname = \"g\"\nconvention = \"general\"\ngravity = [0.0, 0.0, -9.81]\n\n\
        [fluid]\npreset = \"freshwater\"\n\n\
        [[link]]\nname = \"l1\"\njoint = \"prismatic\"\norigin = [0.0, 0.0, 0.1]\nrpy_deg = [0.0, 90.0, 0.0]\naxis = [0.0, 0.0, 1.0]\n\
        mass = 1.5\ncom = [0.0, 0.0, 0.1]\ninertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]]\n\
        cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.0, 0.0, 0.2], diameter = 0.05, cd = \"dnv\", cf = 0.005 }]\nvolume = 0.0004\ncob = [0.0, 0.0, 0.1]\n\n\
        [[link]]\nname = \"l2\"\norigin = [0.0, 0.0, 0.2]\nrpy = [0.1, 0.0, 0.0]\naxis = [1.0, 1.0, 0.0]\nmass = 0.5\n\
        inertia = [[0.002, 0.0, 0.0], [0.0, 0.002, 0.0], [0.0, 0.0, 0.001]]\n\n\
        [tool]\norigin = [0.0, 0.0, 0.1]\nrpy = [0.0, 0.0, 0.5]\n\n\
        [payload]\nmass = 1.0\ncom = [0.0, 0.0, 0.02]\ninertia = [[0.001, 0.0, 0.0], [0.0, 0.001, 0.0], [0.0, 0.0, 0.001]]\nvolume = 0.0002\n";
    vec![LIN2010.to_string(), dh, general.to_string()]
}

/// What a loaded model must be: finite, usable by the algorithms without a panic.
fn check_usable(m: &Model) {
    assert!(m.dof() >= 1);
    for b in &m.bodies {
        assert!(b.inertia.iter().all(|x| x.is_finite()));
    }
    let n = m.dof();
    let mut data = Data::new(m);
    let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.2).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.5 - 0.1 * i as f64).collect();
    let tau = crate::rnea(m, &mut data, &q, &qd, &qd, None, crate::Terms::ALL).map(|t| t.to_vec());
    let _ = crate::mass_matrix(m, &mut data, &q);
    if let Ok(tau) = tau {
        let _ = crate::forward_dynamics(m, &mut data, &q, &qd, &tau, None);
    }
}

#[test]
fn fuzz_no_input_panics() {
    let seeds = seeds();
    for s in &seeds {
        let m = load_str(s, "seed.toml").unwrap_or_else(|e| panic!("seed does not load: {e}"));
        check_usable(&m);
    }
    let mut rng = Rng(0x5EED_1234_ABCD_0001);
    let (mut loaded, mut refused) = (0usize, 0usize);
    for iter in 0..40_000 {
        let mut text = seeds[iter % seeds.len()].clone();
        for _ in 0..1 + rng.below(3) {
            text = mutate(&mut rng, &text);
        }
        let outcome = std::panic::catch_unwind(|| match load_str(&text, "fuzz.toml") {
            Ok(m) => {
                check_usable(&m);
                for w in &m.warnings {
                    assert!(w.starts_with("fuzz.toml") && !w.contains('\n'), "warning not one line: {w:?}");
                }
                true
            }
            Err(e) => {
                let shown = e.to_string();
                assert!(matches!(e, Error::Model { .. }), "not a model error: {shown}");
                assert!(shown.starts_with("fuzz.toml") && !shown.contains('\n'), "not one line: {shown:?}");
                false
            }
        });
        match outcome {
            Ok(true) => loaded += 1,
            Ok(false) => refused += 1,
            Err(_) => panic!("iteration {iter}: the loader panicked on:\n{text}"),
        }
    }
    // the mutations reach both outcomes often (a fuzz that only ever fails to parse tests little)
    assert!(loaded > 2000 && refused > 20_000, "loaded {loaded}, refused {refused}");
}

#[test]
fn a_parent_must_come_before_and_not_be_the_link_itself() {
    let link = |name: &str, parent: &str| {
        format!("[[link]]\nname = \"{name}\"\nparent = \"{parent}\"\nmass = 1.0\ninertia = [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]\n")
    };
    let file = |links: &str| format!("[model]\nname = \"t\"\n{links}");
    let e = load_str(&file(&link("a", "a")), "t.toml").unwrap_err().to_string();
    assert!(e.contains("link[1].parent") && e.contains("its own parent"), "{e}");
    let e = load_str(&file(&(link("a", "base") + &link("b", "c") + &link("c", "a"))), "t.toml").unwrap_err().to_string();
    assert!(e.contains("link[2].parent") && e.contains("comes later"), "{e}");
    let m = load_str(&file(&(link("a", "base") + &link("b", "a") + &link("c", "a"))), "t.toml").unwrap();
    assert_eq!(m.parents, vec![None, Some(0), Some(0)]);
}

#[test]
fn joint_names_default_to_link_names_and_may_differ() {
    let m = load_str(LIN2010, "arm.toml").unwrap();
    let joints: Vec<_> = m.joints.iter().map(|j| j.name.as_str()).collect();
    let links: Vec<_> = m.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(joints, links);
    let t = edited("name = \"shoulder\"", "name = \"shoulder\"\njoint_name = \"j_shoulder\"");
    let m = load_str(&t, "arm.toml").unwrap();
    assert_eq!(m.joints[0].name, "j_shoulder");
    assert_eq!(m.links[0].name, "shoulder");
    // a joint name that another joint has is refused, at the key that gave it
    let t = edited("name = \"shoulder\"", "name = \"shoulder\"\njoint_name = \"elbow\"");
    let (_, field, message) = fault(&t);
    assert_eq!(field, "link[2].name");
    assert!(message.contains("link[1]'s joint"), "{message}");
}

#[test]
fn lumped_bodies_load_with_their_defaults_and_faults() {
    let with = |table: &str| edited("name = \"elbow\"", &format!("name = \"elbow\"\nlumped = [{table}]"));
    let m = load_str(&with("{ added_mass = [1, 2, 3, 0.1, 0.2, 0.3], quadratic_damping = [5, 5, 5, 0, 0, 0] }"), "arm.toml").unwrap();
    let l = &m.links[1].lumped[0];
    // at the link's centre of buoyancy, in the link's axes, by default
    assert_eq!(l.placement.origin(), m.links[1].cob);
    assert_eq!(l.placement.rotation(), crate::spatial::Mat3::identity());
    assert_eq!(l.added_mass[(2, 2)], 3.0);
    assert!(m.bodies[1].wet && m.bodies[1].damping.len() == 1);
    // dry: no added mass, no damping
    let dry = m.with_fluid(None);
    assert!(!dry.bodies[1].wet && dry.bodies[1].damping.is_empty());
    let (_, field, message) = fault(&with("{ at = [0, 0, 0] }"));
    assert_eq!(field, "link[2].lumped[1]");
    assert!(message.contains("gives none of"), "{message}");
    let m = load_str(&with("{ quadratic_cross = [{ i = 1, j = 2, k = 6, c = 4.0 }, { i = 5, j = 3, k = 3, c = -1.5, abs = false }] }"), "arm.toml").unwrap();
    let cross = &m.links[1].lumped[0].cross;
    assert_eq!((cross[0].i, cross[0].j, cross[0].k, cross[0].abs), (0, 1, 5, true));
    assert_eq!((cross[1].c, cross[1].abs), (-1.5, false));
    let (_, field, message) = fault(&with("{ quadratic_cross = [{ i = 7, j = 2, k = 6, c = 4.0 }] }"));
    assert_eq!(field, "link[2].lumped[1].quadratic_cross[1].i");
    assert!(message.contains("1 to 6"), "{message}");
    let (_, field, message) = fault(&with("{ quadratic_damping = [5, 5, -5, 0, 0, 0] }"));
    assert_eq!(field, "link[2].lumped[1].quadratic_damping");
    assert!(message.contains("positive magnitudes"), "{message}");
    let mut rows = vec![[0.0; 6]; 6];
    rows[0][1] = 1.0;
    let rows: Vec<String> = rows.iter().map(|r| format!("{r:?}")).collect();
    let (_, field, message) = fault(&with(&format!("{{ added_mass = [{}] }}", rows.join(", "))));
    assert_eq!(field, "link[2].lumped[1].added_mass");
    assert!(message.contains("symmetric"), "{message}");
    let (_, field, message) = fault(&with("{ added_mass = [1, 1, -1, 0, 0, 0] }"));
    assert_eq!(field, "link[2].lumped[1].added_mass");
    assert!(message.contains("positive semi-definite"), "{message}");
    let (_, field, _) = fault(&with("{ added_mass = [1, 1, 1, 0, 0, 0], at = [0, 0] }"));
    assert!(field.starts_with("link[2]"), "{field}");
}

#[test]
fn names_with_control_characters_are_refused() {
    for (from, to, field) in [
        ("name = \"lin2010\"", "name = \"x\\\"\\\"\\\"\\nimport os\"", "model.name"),
        ("name = \"shoulder\"", "name = \"sh\\toulder\"", "link[1].name"),
        ("name = \"shoulder\"", "name = \"shoulder\"\njoint_name = \"j\\u2028x\"", "link[1].joint_name"),
        ("name = \"elbow\"", "name = \"elbow\"\nparent = \"sh\\u0000\"", "link[2].parent"),
    ] {
        let (_, f, message) = fault(&edited(from, to));
        assert_eq!(f, field);
        assert!(message.contains("control character"), "{message}");
    }
    // printable Unicode is a name like any other
    let m = load_str(&edited("name = \"shoulder\"", "name = \"épaule ✓ 肩\""), "arm.toml").unwrap();
    assert_eq!(m.links[0].name, "épaule ✓ 肩");
}

#[test]
fn a_base_mounted_in_the_world_turns_gravity_and_the_current_into_the_base_frame() {
    let t = edited("[fluid]", "[base]\nxyz = [1.0, 2.0, 3.0]\nrpy_deg = [90.0, 0.0, 0.0]\n\n[fluid]")
        .replacen("current = [0.0, 0.0, 0.0]", "current = [0.0, 0.0, 0.5]", 1);
    let m = load_str(&t, "arm.toml").unwrap();
    let r = m.mount.rotation();
    assert!((m.mount.origin() - Vec3::new(1.0, 2.0, 3.0)).norm() < 1e-15);
    // R g_base = g_world: the world's -z is the base's -y when the base is turned +90° about x
    let plain = load_str(LIN2010, "arm.toml").unwrap();
    assert!((r * m.gravity - plain.gravity).norm() < 1e-12, "{:?}", m.gravity);
    assert!((m.gravity - Vec3::new(0.0, plain.gravity.z, 0.0)).norm() < 1e-12, "{:?}", m.gravity);
    assert!((r * m.fluid.unwrap().current - Vec3::new(0.0, 0.0, 0.5)).norm() < 1e-12);
    let (_, field, _) = fault(&edited("[fluid]", "[base]\nxyz = [1.0, nan, 3.0]\n\n[fluid]"));
    assert_eq!(field, "base.xyz");
    let (_, field, _) = fault(&edited("[fluid]", "[base]\nrpy = [1.0, 0.0, 0.0]\nrpy_deg = [1.0, 0.0, 0.0]\n\n[fluid]"));
    assert!(field.starts_with("base.rpy"), "{field}");
}

#[test]
fn only_a_regular_file_of_bounded_size_is_read() {
    let dir = std::env::temp_dir().join(format!("hydroarm-read-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("lin2010")).unwrap();
    // a folder is not a model file (that a folder named like a built-in does not hide the
    // built-in is tested from the command line, in tests/test_hostile.py: it needs a cwd)
    let folder = read_source(dir.join("lin2010").to_str().unwrap());
    assert!(folder.unwrap_err().to_string().contains("is a folder, not a model file"));
    let e = read_source("/dev/zero").unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
    let big = dir.join("big.toml");
    std::fs::write(&big, vec![b'#'; (MAX_FILE_BYTES + 1) as usize]).unwrap();
    let e = read_source(big.to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("larger than 10 MB"), "{e}");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, b"[model]\nname = \"\xff\"\n").unwrap();
    let e = read_source(bad.to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("not UTF-8") && e.contains("bad.toml"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn values_beyond_a_plausible_magnitude_are_refused_by_name() {
    // #14: these loaded and gave NaN torques, or an error that blamed the controller's kp
    let mass = LIN2010.lines().find(|l| l.trim_start().starts_with("mass =")).unwrap();
    expect(&edited(mass, "mass = 1e308"), "mass = 1e308", "link[1].mass", "1e308 kg is beyond 1e9 kg");
    let g = LIN2010.lines().find(|l| l.trim_start().starts_with("gravity")).unwrap();
    expect(&edited(g, "gravity = 1e308"), "gravity = 1e308", "model.gravity", "m/s²");
    let a = LIN2010.lines().find(|l| l.trim_start().starts_with("a = ") && !l.contains("a = 0.0")).unwrap();
    let (line, field, message) = fault(&edited(a, "a = 1e300"));
    assert!(field.ends_with(".a") && message.contains("1e300 m") && line.is_some(), "{field}: {message}");
    // the bounds are far from any arm: a 10 km reach, a million-tonne body still load
    assert!(load_str(&edited(mass, "mass = 1e6"), "arm.toml").is_ok());
}
