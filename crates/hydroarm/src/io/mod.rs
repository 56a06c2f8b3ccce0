//! The model file (TOML, schema v1 — `docs/model-file.md`): parsed with serde, validated
//! with errors that name the file, the field, its line and the fault.
//!
//! A model file is data: nothing in it is evaluated.

pub mod extent;
mod locate;
mod schema;
pub mod simulation;

use std::path::Path;

use crate::error::{Error, Result};
use crate::hydro::{Cylinder, DragCoefficient, Fluid, Lumped};
use crate::joint::{Joint, JointKind};
use crate::model::{FrameSpec, Link, LinkSpec, Model, Payload, Thruster};
use crate::spatial::{Mat3, Mat6, Pose, Vec3};

pub use simulation::SimulationSpec;
pub use schema::{
    CdSpec, CylinderSection, FileSchema, FluidSection, FrameSection, GravitySpec, LinkSection, LumpedSection, Matrix6,
    PayloadSection, ThrusterSection, ToolSection, VehicleSection,
};

/// Built-in example models, by name: `(name, TOML text)`.
pub const BUILTIN: &[(&str, &str)] = &[
    ("lin2010", include_str!("../../../../examples/lin2010.toml")),
    // made from real robot descriptions by scripts/builtins.py
    ("alpha5", include_str!("../../../../examples/alpha5.toml")),
    ("oberon7", include_str!("../../../../examples/oberon7.toml")),
    // vehicles carrying arms (floating bases)
    ("bluerov2_alpha5", include_str!("../../../../examples/bluerov2_alpha5.toml")),
    ("rexrov_oberon7", include_str!("../../../../examples/rexrov_oberon7.toml")),
];

/// A serde error message of the model-file schema in the loader's words ("expected a number
/// (every joint) or an array ..." for an untagged enum's "did not match any variant").
pub fn reword_serde(message: &str) -> String {
    locate::reword(message.trim())
}

/// The largest model file read, bytes: a real arm's file is a few kB.
pub const MAX_FILE_BYTES: u64 = 10_000_000;

/// The text and the file label of a built-in name or a path: a name without a path
/// separator or `.toml` that is not an existing regular file is looked up among the
/// built-ins. Only a regular file is read (never a FIFO, a device or a folder), and at most
/// [`MAX_FILE_BYTES`] of it.
pub fn read_source(name_or_path: &str) -> Result<(String, String)> {
    let p = Path::new(name_or_path);
    let builtin = BUILTIN.iter().any(|(n, _)| *n == name_or_path);
    let is_file = p.is_file();
    if is_file || (!builtin && (p.exists() || name_or_path.contains('/') || name_or_path.ends_with(".toml"))) {
        let file = locate::one_line(&p.display().to_string());
        let fault = |message: String| Error::Model { file: file.clone(), line: None, field: String::new(), message };
        if p.exists() && !is_file {
            let what = if p.is_dir() { "a folder" } else { "not a regular file (a pipe, a device or a socket)" };
            return Err(fault(format!("cannot read: it is {what}, not a model file")));
        }
        let f = std::fs::File::open(p).map_err(|e| fault(format!("cannot read: {e}")))?;
        let mut bytes = vec![];
        use std::io::Read;
        f.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(|e| fault(format!("cannot read: {e}")))?;
        if bytes.len() as u64 > MAX_FILE_BYTES {
            return Err(fault(format!("cannot read: larger than {} MB, not a model file", MAX_FILE_BYTES / 1_000_000)));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            fault(format!("cannot read: not UTF-8 text (a byte that is not UTF-8 at offset {})", e.utf8_error().valid_up_to()))
        })?;
        return Ok((text, file));
    }
    match BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        Some((n, text)) => Ok((text.to_string(), format!("<builtin {n}>"))),
        None => {
            let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
            let hint = locate::nearest(name_or_path, names.iter().copied())
                .map(|n| format!("; did you mean `{n}`?"))
                .unwrap_or_default();
            Err(Error::Model {
                file: locate::one_line(name_or_path),
                line: None,
                field: String::new(),
                message: format!("no such file, and not a built-in model (built-in: {}{hint})", names.join(", ")),
            })
        }
    }
}

/// Load a built-in name or a path (see [`read_source`]).
pub fn load(name_or_path: &str) -> Result<Model> {
    let (text, file) = read_source(name_or_path)?;
    load_str(&text, &file)
}

/// Load a built-in example by name.
pub fn load_builtin(name: &str) -> Result<Model> {
    load(name)
}

/// Parse model-file text as a TOML document, by the parser [`load_str`] uses (TOML 1.1),
/// without the schema: what the other layers (the Python package's exporters, the symbolic
/// layer, the command line) read a model file's tables from, so that a file reads the same
/// everywhere. Errors as [`load_str`]'s.
pub fn parse_document(text: &str, file: &str) -> Result<toml::Table> {
    let file = &locate::one_line(file);
    extent::check(text, file)?;
    toml::from_str(text).map_err(|e| locate::toml_error(text, file, &e))
}

/// Parse and validate model-file text; `file` names it in errors and warnings.
///
/// Every error is one line, `FILE:LINE: FIELD: FAULT` (the line where the file has the field
/// or its table); every warning in [`Model::warnings`] has the same form.
pub fn load_str(text: &str, file: &str) -> Result<Model> {
    let file = &locate::one_line(file);
    let extent = extent::check(text, file)?;
    if let Some(skeleton) = extent.skeleton(text) {
        // an unknown key, said without first building the long arrays' values
        if let Err(e) = toml::from_str::<FileSchema>(&skeleton) {
            if e.message().starts_with("unknown field") {
                return Err(locate::toml_error(&skeleton, file, &e));
            }
        }
    }
    let schema: FileSchema = toml::from_str(text).map_err(|e| locate::toml_error(text, file, &e))?;
    let mut warnings = vec![];
    let doc: toml::Table = toml::from_str(text).map_err(|e| locate::toml_error(text, file, &e))?;
    let mut model = check_magnitudes(&doc, "").and_then(|()| build(&schema, &mut warnings)).map_err(|e| {
        // whatever part of the build refused the file, the error is the file's
        let (field, message) = match e {
            Error::Model { field, message, .. } => (field, message),
            Error::Value { arg, message } => (arg, message),
            Error::Shape { arg, expected, got } => (arg, format!("expected shape {expected}, got {got}")),
            Error::Simulation { message, .. } => (String::new(), message),
        };
        Error::Model {
            file: file.into(),
            line: locate::field_line(text, &field),
            field: locate::one_line(&field),
            message: locate::one_line(&message),
        }
    })?;
    model.warnings = warnings
        .into_iter()
        .map(|w| {
            let e = Error::Model {
                file: file.into(),
                line: locate::field_line(text, &w.field),
                field: w.field,
                message: w.message,
            };
            locate::one_line(&e.to_string())
        })
        .collect();
    Ok(model)
}

/// The largest magnitude each physical value of a model file may have, by key, with its unit:
/// beyond these the dynamics' products overflow or lose all precision (a mass of 1e308 kg
/// times g, a length of 1e300 m squared), so a value past them is a slip, not an arm.
const MAGNITUDES: [(&str, f64, &str); 18] = [
    ("a", 1e4, "m"),
    ("d", 1e4, "m"),
    ("origin", 1e4, "m"),
    ("xyz", 1e4, "m"),
    ("com", 1e4, "m"),
    ("cob", 1e4, "m"),
    ("from", 1e4, "m"),
    ("to", 1e4, "m"),
    ("at", 1e4, "m"),
    ("diameter", 1e3, "m"),
    ("mass", 1e9, "kg"),
    ("inertia", 1e12, "kg m²"),
    ("volume", 1e6, "m³"),
    ("gravity", 1e4, "m/s²"),
    ("density", 1e5, "kg/m³"),
    ("current", 1e3, "m/s"),
    ("added_mass", 1e12, "kg, kg m, kg m²"),
    ("linear_damping", 1e12, "N s/m, N m s/rad"),
];

/// Refuse a physical value beyond its [`MAGNITUDES`] bound, naming the field as the other
/// errors do (`link[2].mass`, `link[1].cylinders[1].diameter`).
fn check_magnitudes(table: &toml::Table, prefix: &str) -> Result<()> {
    for (key, value) in table {
        let field = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match value {
            toml::Value::Table(t) => check_magnitudes(t, &field)?,
            toml::Value::Array(items) if items.iter().all(|v| v.is_table()) && !items.is_empty() => {
                for (k, v) in items.iter().enumerate() {
                    if let toml::Value::Table(t) = v {
                        check_magnitudes(t, &format!("{field}[{}]", k + 1))?;
                    }
                }
            }
            _ => {
                let key = if key == "quadratic_damping" { "linear_damping" } else { key.as_str() };
                if let Some((_, max, unit)) = MAGNITUDES.iter().find(|(k, _, _)| *k == key) {
                    if let Some(x) = largest(value) {
                        if x.is_finite() && x.abs() > *max {
                            return err(field, format!("{x:e} {unit} is beyond {max:e} {unit}, the largest this model takes (its products would overflow): check the units"));
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// The number of largest magnitude in a number or a (nested) array of numbers.
fn largest(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Array(a) => a.iter().filter_map(largest).fold(None, |m: Option<f64>, x| match m {
            Some(y) if y.abs() >= x.abs() => Some(y),
            _ => Some(x),
        }),
        _ => None,
    }
}

/// A suspicious but usable value, found while building.
struct Warning {
    field: String,
    message: String,
}

/// The warnings of one build.
type Warnings = Vec<Warning>;

fn warn(warnings: &mut Warnings, field: impl Into<String>, message: impl Into<String>) {
    warnings.push(Warning { field: field.into(), message: message.into() });
}

fn err<T>(field: impl Into<String>, message: impl Into<String>) -> Result<T> {
    Err(Error::model(field, message))
}

fn vec3(x: [f64; 3]) -> Vec3 {
    Vec3::new(x[0], x[1], x[2])
}

/// Check that every number is finite.
fn finite(field: &str, xs: &[f64]) -> Result<()> {
    match xs.iter().find(|x| !x.is_finite()) {
        Some(x) => err(field, format!("must be finite, got {x}")),
        None => Ok(()),
    }
}

/// A name without control characters or line breaks (Unicode `Cc`, U+2028, U+2029): it is
/// printed, used in file names and written into generated code.
fn printable(field: &str, name: &str) -> Result<()> {
    match name.chars().find(|c| c.is_control() || matches!(c, '\u{2028}' | '\u{2029}')) {
        Some(c) => err(field, format!("{name:?} contains the control character U+{:04X}: names must be printable", c as u32)),
        None => Ok(()),
    }
}

fn positive(field: &str, x: f64) -> Result<f64> {
    finite(field, &[x])?;
    if x > 0.0 {
        Ok(x)
    } else {
        err(field, format!("must be positive, got {x}"))
    }
}

fn non_negative(field: &str, x: f64) -> Result<f64> {
    finite(field, &[x])?;
    if x >= 0.0 {
        Ok(x)
    } else {
        err(field, format!("must not be negative, got {x}"))
    }
}

/// An angle given in radians (`key`) or degrees (`key_deg`), not both.
fn angle(prefix: &str, key: &str, rad: Option<f64>, deg: Option<f64>) -> Result<f64> {
    match (rad, deg) {
        (Some(_), Some(_)) => err(
            format!("{prefix}.{key}"),
            format!("conflicting units: `{key}_deg` is given too (give radians or degrees, not both)"),
        ),
        (Some(r), None) => {
            finite(&format!("{prefix}.{key}"), &[r])?;
            Ok(r)
        }
        (None, Some(d)) => {
            finite(&format!("{prefix}.{key}_deg"), &[d])?;
            Ok(d.to_radians())
        }
        (None, None) => Ok(0.0),
    }
}

/// An inertia tensor about the centre of mass: symmetric, positive definite, principal
/// moments obeying the triangle inequality `I1 <= I2 + I3` (and its permutations).
fn inertia(field: &str, m: [[f64; 3]; 3]) -> Result<Mat3> {
    finite(field, &m.concat())?;
    let i = Mat3::from_fn(|r, c| m[r][c]);
    // work on I / max|I_rc| so that neither tiny nor huge entries under- or overflow
    let scale = i.abs().max();
    if scale == 0.0 {
        return err(field, "must be positive definite (all entries are zero)");
    }
    let unit = i / scale;
    if (unit - unit.transpose()).abs().max() > 1e-9 {
        return err(field, "must be symmetric (entry [r][c] must equal [c][r])");
    }
    let Some(eig) = nalgebra::SymmetricEigen::try_new(unit, f64::EPSILON, 1000) else {
        return err(field, "its principal moments could not be computed");
    };
    let e = eig.eigenvalues * scale;
    let (e0, e1, e2) = (e[0], e[1], e[2]);
    if eig.eigenvalues.min() <= 0.0 {
        return err(field, format!("must be positive definite (principal moments {e0:.4e}, {e1:.4e}, {e2:.4e})"));
    }
    let tol = 1e-9 * scale;
    if e0 > e1 + e2 + tol || e1 > e0 + e2 + tol || e2 > e0 + e1 + tol {
        return err(
            field,
            format!(
                "principal moments {e0:.4e}, {e1:.4e}, {e2:.4e} break the triangle inequality (no real body has them)"
            ),
        );
    }
    Ok(i)
}

fn joint_kind(field: &str, kind: &Option<String>) -> Result<JointKind> {
    match kind.as_deref() {
        None | Some("revolute") => Ok(JointKind::Revolute),
        Some("continuous") => Ok(JointKind::Continuous),
        Some("prismatic") => Ok(JointKind::Prismatic),
        Some("fixed") => Ok(JointKind::Fixed),
        Some(other @ ("floating" | "planar")) => err(
            field,
            format!("joint type {other:?} is not supported yet (expected \"revolute\", \"continuous\", \"prismatic\" or \"fixed\")"),
        ),
        Some(other) => err(
            field,
            format!("unknown joint type {other:?} (expected \"revolute\", \"continuous\", \"prismatic\" or \"fixed\")"),
        ),
    }
}

/// The placement of a general joint: `origin`, then `rpy` (roll-pitch-yaw, `Rz(y) Ry(p) Rx(r)`).
fn general_pose(
    prefix: &str,
    origin: Option<[f64; 3]>,
    rpy: Option<[f64; 3]>,
    rpy_deg: Option<[f64; 3]>,
) -> Result<Pose> {
    let o = origin.unwrap_or([0.0; 3]);
    finite(&format!("{prefix}.origin"), &o)?;
    let rpy = match (rpy, rpy_deg) {
        (Some(_), Some(_)) => {
            return err(
                format!("{prefix}.rpy"),
                "conflicting units: `rpy_deg` is given too (give radians or degrees, not both)",
            )
        }
        (Some(r), None) => {
            finite(&format!("{prefix}.rpy"), &r)?;
            r
        }
        (None, Some(d)) => {
            finite(&format!("{prefix}.rpy_deg"), &d)?;
            [d[0].to_radians(), d[1].to_radians(), d[2].to_radians()]
        }
        (None, None) => [0.0; 3],
    };
    let r = Pose::rot_axis(&Vec3::z(), rpy[2])
        .then(&Pose::rot_axis(&Vec3::y(), rpy[1]))
        .then(&Pose::rot_axis(&Vec3::x(), rpy[0]));
    Ok(Pose { r: r.r, p: vec3(o).into() })
}

/// The keys of a placement row that a file gave, by convention: D-H (`mdh` and `dh`) and
/// general. A row must use only its model's convention's keys.
struct RowKeys {
    dh: Vec<&'static str>,
    general: Vec<&'static str>,
}

impl RowKeys {
    fn of_link(l: &LinkSection) -> Self {
        RowKeys::new(
            [
                ("a", l.a.is_some()),
                ("alpha", l.alpha.is_some()),
                ("alpha_deg", l.alpha_deg.is_some()),
                ("d", l.d.is_some()),
            ],
            [("theta", l.theta.is_some()), ("theta_deg", l.theta_deg.is_some())],
            [
                ("origin", l.origin.is_some()),
                ("rpy", l.rpy.is_some()),
                ("rpy_deg", l.rpy_deg.is_some()),
                ("axis", l.axis.is_some()),
            ],
        )
    }

    fn of_frame(t: &FrameSection) -> Self {
        RowKeys::new(
            [
                ("a", t.a.is_some()),
                ("alpha", t.alpha.is_some()),
                ("alpha_deg", t.alpha_deg.is_some()),
                ("d", t.d.is_some()),
            ],
            [("theta", t.theta.is_some()), ("theta_deg", t.theta_deg.is_some())],
            [
                ("origin", t.origin.is_some()),
                ("rpy", t.rpy.is_some()),
                ("rpy_deg", t.rpy_deg.is_some()),
                ("axis", false),
            ],
        )
    }

    fn new(
        dh: [(&'static str, bool); 4],
        theta: [(&'static str, bool); 2],
        general: [(&'static str, bool); 4],
    ) -> Self {
        let given =
            |keys: &[(&'static str, bool)]| keys.iter().filter(|(_, g)| *g).map(|(k, _)| *k).collect::<Vec<_>>();
        RowKeys { dh: [given(&dh), given(&theta)].concat(), general: given(&general) }
    }

    /// An error naming the first key of the wrong convention, if there is one.
    fn check(&self, prefix: &str, convention: &str) -> Result<()> {
        let (wrong, belong) = match convention {
            "general" => (&self.dh, "D-H conventions \"mdh\" and \"dh\""),
            _ => (&self.general, "convention \"general\""),
        };
        let Some(key) = wrong.first() else { return Ok(()) };
        let mixed = if convention == "general" { !self.general.is_empty() } else { !self.dh.is_empty() };
        let what = if mixed { "this row mixes the two conventions; " } else { "" };
        err(
            format!("{prefix}.{key}"),
            format!("{what}the key belongs to the {belong}, but the model's convention is \"{convention}\" (set `convention` in [model] or use its keys)"),
        )
    }
}

/// A D-H row `(a, alpha, d, theta)`, angles in radians.
fn dh_row(
    prefix: &str,
    a: Option<f64>,
    alpha: (Option<f64>, Option<f64>),
    d: Option<f64>,
    theta: (Option<f64>, Option<f64>),
) -> Result<[f64; 4]> {
    let a = a.unwrap_or(0.0);
    let d = d.unwrap_or(0.0);
    finite(&format!("{prefix}.a"), &[a])?;
    finite(&format!("{prefix}.d"), &[d])?;
    let alpha = angle(prefix, "alpha", alpha.0, alpha.1)?;
    let theta = angle(prefix, "theta", theta.0, theta.1)?;
    Ok([a, alpha, d, theta])
}

fn build_joint(convention: &str, i: usize, l: &LinkSection) -> Result<Joint> {
    let prefix = format!("link[{i}]");
    let name = l.joint_name.clone().or_else(|| l.name.clone()).unwrap_or_else(|| format!("joint{i}"));
    let kind = joint_kind(&format!("{prefix}.joint"), &l.joint)?;
    RowKeys::of_link(l).check(&prefix, convention)?;
    match convention {
        "mdh" | "dh" => {
            let [a, alpha, d, theta] = dh_row(&prefix, l.a, (l.alpha, l.alpha_deg), l.d, (l.theta, l.theta_deg))?;
            Ok(if convention == "mdh" {
                Joint::mdh(&name, kind, a, alpha, d, theta)
            } else {
                Joint::dh(&name, kind, a, alpha, d, theta)
            })
        }
        _ if kind == JointKind::Fixed => {
            if l.axis.is_some() {
                return err(format!("{prefix}.axis"), "a fixed joint has no axis");
            }
            Ok(Joint::fixed(&name, general_pose(&prefix, l.origin, l.rpy, l.rpy_deg)?))
        }
        _ => {
            let pre = general_pose(&prefix, l.origin, l.rpy, l.rpy_deg)?;
            let axis = vec3(l.axis.unwrap_or([0.0, 0.0, 1.0]));
            finite(&format!("{prefix}.axis"), axis.as_slice())?;
            // normalise by the largest component first: |axis| itself may overflow
            let axis = axis / axis.amax().max(f64::MIN_POSITIVE);
            if axis.norm() < 1e-12 {
                return err(format!("{prefix}.axis"), "must not be the zero vector");
            }
            Ok(Joint::general(&name, kind, pre, axis, 0.0, Pose::identity()))
        }
    }
}

fn build_cylinder(field: &str, c: &CylinderSection, warnings: &mut Warnings) -> Result<Cylinder> {
    finite(&format!("{field}.from"), &c.from)?;
    finite(&format!("{field}.to"), &c.to)?;
    let (from, to) = (vec3(c.from), vec3(c.to));
    let length = (to - from).norm();
    if length <= 1e-9 {
        return err(format!("{field}.to"), "equals `from`: the cylinder has zero length");
    }
    let diameter = positive(&format!("{field}.diameter"), c.diameter)?;
    let cd = match &c.cd {
        None => DragCoefficient::Fixed(Cylinder::DEFAULT_CD),
        Some(CdSpec::Value(v)) => {
            let v = non_negative(&format!("{field}.cd"), *v)?;
            if v > 3.0 || (v > 0.0 && v < 0.2) {
                warn(
                    warnings,
                    format!("{field}.cd"),
                    format!("{v} is outside the range 0.2..3 of a cylinder's drag coefficient"),
                );
            }
            DragCoefficient::Fixed(v)
        }
        Some(CdSpec::Rule(s)) if s == "dnv" => DragCoefficient::Dnv,
        Some(CdSpec::Rule(s)) => {
            return err(format!("{field}.cd"), format!("expected a number or \"dnv\", got {s:?}"));
        }
    };
    let ca = non_negative(&format!("{field}.ca"), c.ca.unwrap_or(Cylinder::DEFAULT_CA))?;
    if ca > 2.0 {
        warn(
            warnings,
            format!("{field}.ca"),
            format!("{ca} is outside the range 0..2 of a cylinder's added-mass coefficient (potential flow: 1)"),
        );
    }
    let cf = non_negative(&format!("{field}.cf"), c.cf.unwrap_or(0.0))?;
    if cf > 0.1 {
        warn(
            warnings,
            format!("{field}.cf"),
            format!("{cf} is large for a skin-friction coefficient (typically below 0.01)"),
        );
    }
    Ok(Cylinder::new(from, to, diameter, cd, ca, cf))
}

/// How far `p` lies outside the surface of the nearest cylinder, m.
fn outside(p: &Vec3, cylinders: &[Cylinder]) -> f64 {
    cylinders
        .iter()
        .map(|c| {
            // nearest point of the axis segment from + s (to - from), s in [0, 1]
            let axis = c.to - c.from;
            let s = ((p - c.from).dot(&axis) / axis.norm_squared()).clamp(0.0, 1.0);
            ((p - c.from - s * axis).norm() - 0.5 * c.diameter).max(0.0)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The size of a link's wet geometry: the largest distance between two cylinder ends plus
/// the largest diameter, m.
fn extent(cylinders: &[Cylinder]) -> f64 {
    let ends: Vec<Vec3> = cylinders.iter().flat_map(|c| [c.from, c.to]).collect();
    let span = ends.iter().flat_map(|a| ends.iter().map(move |b| (a - b).norm())).fold(0.0, f64::max);
    span + cylinders.iter().map(|c| c.diameter).fold(0.0, f64::max)
}

fn build_link(prefix: &str, default_name: &str, l: &LinkSection, fixed: bool, warnings: &mut Warnings) -> Result<Link> {
    let name = l.name.clone().unwrap_or_else(|| default_name.to_string());
    // a fixed link may be massless (a frame only); a moving one needs its mass and inertia
    let mass = match (l.mass, fixed) {
        (Some(m), false) => positive(&format!("{prefix}.mass"), m)?,
        (Some(m), true) => non_negative(&format!("{prefix}.mass"), m)?,
        (None, false) => return err(format!("{prefix}.mass"), "required, but missing"),
        (None, true) => 0.0,
    };
    let com = l.com.unwrap_or([0.0; 3]);
    finite(&format!("{prefix}.com"), &com)?;
    let inertia = match (l.inertia, fixed) {
        (Some(i), _) if mass == 0.0 && i.concat().iter().all(|x| *x == 0.0) => Mat3::zeros(),
        (Some(i), _) => inertia(&format!("{prefix}.inertia"), i)?,
        (None, false) => return err(format!("{prefix}.inertia"), "required, but missing"),
        (None, true) if mass > 0.0 => return err(format!("{prefix}.inertia"), "required when the link has a mass"),
        (None, true) => Mat3::zeros(),
    };
    if mass == 0.0 && inertia != Mat3::zeros() {
        return err(format!("{prefix}.inertia"), "a massless link has no inertia (give a mass, or zeros)");
    }
    let cylinders = l
        .cylinders
        .iter()
        .enumerate()
        .map(|(k, c)| build_cylinder(&format!("{prefix}.cylinders[{}]", k + 1), c, warnings))
        .collect::<Result<Vec<_>>>()?;
    let mut link = Link::dry(&name, mass, vec3(com), inertia).with_cylinders(cylinders);
    if let Some(v) = l.volume {
        link.volume = non_negative(&format!("{prefix}.volume"), v)?;
    }
    if let Some(b) = l.cob {
        finite(&format!("{prefix}.cob"), &b)?;
        link.cob = vec3(b);
    } else if l.volume.is_some() && link.cylinders.is_empty() {
        link.cob = link.com;
    }
    link.lumped = l
        .lumped
        .iter()
        .enumerate()
        .map(|(k, b)| build_lumped(&format!("{prefix}.lumped[{}]", k + 1), b, &link.cob))
        .collect::<Result<Vec<_>>>()?;
    // the centre of mass, and a centre of buoyancy given by hand, lie in or near the link's
    // geometry: farther from its cylinders than half the link's size is a mistake (a sign,
    // a unit, a frame)
    if !link.cylinders.is_empty() {
        let size = extent(&link.cylinders);
        let given_cob = l.cob.map(|_| ("cob", link.cob));
        for (what, p) in std::iter::once(("com", link.com)).chain(given_cob) {
            let off = outside(&p, &link.cylinders);
            if off > 0.5 * size {
                warn(
                    warnings,
                    format!("{prefix}.{what}"),
                    format!(
                        "[{:.3}, {:.3}, {:.3}] m lies {off:.3} m outside the link's cylinders (the link is {size:.3} m across); check its frame and units",
                        p[0], p[1], p[2]
                    ),
                );
            }
        }
    }
    // a link much denser than any metal, or lighter than foam, has its mass or volume wrong
    if link.volume > 0.0 && mass > 0.0 {
        let density = mass / link.volume;
        if !(50.0..=25_000.0).contains(&density) {
            let field = if l.volume.is_some() { "volume" } else { "mass" };
            warn(
                warnings,
                format!("{prefix}.{field}"),
                format!("mass {mass} kg in {:.4e} m³ is a density of {density:.4e} kg/m³, outside 50..25000; check the units", link.volume),
            );
        }
    }
    Ok(link)
}

/// A 6×6 coefficient matrix: finite, and symmetric positive semi-definite where `symmetric`
/// (an added mass), else with a non-negative diagonal (a damping).
fn matrix6(field: &str, m: &Matrix6, symmetric: bool) -> Result<Mat6> {
    let out = match m {
        Matrix6::Diagonal(d) => Mat6::from_diagonal(&crate::spatial::Vec6::from_row_slice(d)),
        Matrix6::Full(rows) => Mat6::from_fn(|i, j| rows[i][j]),
    };
    finite(field, out.as_slice())?;
    let scale = out.amax().max(f64::MIN_POSITIVE);
    if symmetric {
        if (out - out.transpose()).amax() > 1e-9 * scale {
            return err(field, "must be symmetric (entry [r][c] must equal [c][r])");
        }
        let min = out.symmetric_eigenvalues().min();
        if min < -1e-9 * scale {
            return err(field, format!("must be positive semi-definite (an eigenvalue is {min:.4e}): added mass takes energy, never gives it"));
        }
    } else if (0..6).any(|k| out[(k, k)] < 0.0) {
        return err(field, "its diagonal must not be negative (give damping as positive magnitudes: f = -D v)");
    }
    Ok(out)
}

/// A lumped wet body; its point defaults to the link's centre of buoyancy `cob`.
fn build_lumped(prefix: &str, b: &LumpedSection, cob: &Vec3) -> Result<Lumped> {
    let at = match b.at {
        Some(p) => {
            finite(&format!("{prefix}.at"), &p)?;
            vec3(p)
        }
        None => *cob,
    };
    let axes = general_pose(prefix, None, b.rpy, b.rpy_deg)?;
    let added_mass = match &b.added_mass {
        Some(m) => matrix6(&format!("{prefix}.added_mass"), m, true)?,
        None => Mat6::zeros(),
    };
    let linear = match &b.linear_damping {
        Some(m) => matrix6(&format!("{prefix}.linear_damping"), m, false)?,
        None => Mat6::zeros(),
    };
    let quadratic = match b.quadratic_damping {
        Some(q) => {
            let field = format!("{prefix}.quadratic_damping");
            finite(&field, &q)?;
            if q.iter().any(|x| *x < 0.0) {
                return err(field, "must not be negative (give damping as positive magnitudes: f = -Q |v| v)");
            }
            q
        }
        None => [0.0; 6],
    };
    let cross = b
        .quadratic_cross
        .iter()
        .enumerate()
        .map(|(n, t)| {
            let field = format!("{prefix}.quadratic_cross[{}]", n + 1);
            for (key, v) in [("i", t.i), ("j", t.j), ("k", t.k)] {
                if !(1..=6).contains(&v) {
                    return err(format!("{field}.{key}"), format!("an axis is 1 to 6 (u, v, w, p, q, r), got {v}"));
                }
            }
            finite(&format!("{field}.c"), &[t.c])?;
            Ok(crate::hydro::CrossTerm { i: t.i - 1, j: t.j - 1, k: t.k - 1, c: t.c, abs: t.abs.unwrap_or(true) })
        })
        .collect::<Result<Vec<_>>>()?;
    if b.added_mass.is_none() && b.linear_damping.is_none() && b.quadratic_damping.is_none() && cross.is_empty() {
        return err(prefix, "gives none of added_mass, linear_damping, quadratic_damping, quadratic_cross");
    }
    Ok(Lumped { placement: Pose::new(&axes.rotation(), &at), added_mass, linear, quadratic, cross })
}

/// A general placement's keys as given: `origin`, `rpy`, `rpy_deg`.
type GeneralKeys = (Option<[f64; 3]>, Option<[f64; 3]>, Option<[f64; 3]>);

/// The placement of a frame (the tool, a `[[frame]]`): a fixed D-H row, or a general pose.
#[allow(clippy::too_many_arguments)]
fn frame_placement(
    prefix: &str,
    convention: &str,
    a: Option<f64>,
    alpha: (Option<f64>, Option<f64>),
    d: Option<f64>,
    theta: (Option<f64>, Option<f64>),
    general: GeneralKeys,
) -> Result<Pose> {
    match convention {
        "mdh" | "dh" => {
            let [a, alpha, d, theta] = dh_row(prefix, a, alpha, d, theta)?;
            let j = if convention == "mdh" {
                Joint::mdh(prefix, JointKind::Fixed, a, alpha, d, theta)
            } else {
                Joint::dh(prefix, JointKind::Fixed, a, alpha, d, theta)
            };
            Ok(j.pre)
        }
        _ => general_pose(prefix, general.0, general.1, general.2),
    }
}

/// `[tool]` read as the `[[frame]]` called `"tool"`: the same keys.
fn tool_frame(t: &ToolSection) -> FrameSection {
    FrameSection {
        name: "tool".into(),
        parent: t.parent.clone(),
        a: t.a,
        alpha: t.alpha,
        alpha_deg: t.alpha_deg,
        d: t.d,
        theta: t.theta,
        theta_deg: t.theta_deg,
        origin: t.origin,
        rpy: t.rpy,
        rpy_deg: t.rpy_deg,
    }
}

/// A frame's placement in its link; `prefix` names the table in errors.
fn build_frame(prefix: &str, convention: &str, f: &FrameSection) -> Result<Pose> {
    RowKeys::of_frame(f).check(prefix, convention)?;
    frame_placement(prefix, convention, f.a, (f.alpha, f.alpha_deg), f.d, (f.theta, f.theta_deg), (f.origin, f.rpy, f.rpy_deg))
}

/// The link a `parent` key names (an index among the links before `before`), or the base;
/// `None` as the key: `default`.
fn parent_of(field: &str, parent: &Option<String>, names: &[String], before: usize, default: Option<usize>) -> Result<Option<usize>> {
    let Some(p) = parent else { return Ok(default) };
    if p == "base" {
        return Ok(None);
    }
    match names[..before].iter().position(|n| n == p) {
        Some(k) => Ok(Some(k)),
        None if names.get(before) == Some(p) && field.starts_with("link[") => err(field, format!("{p:?} is this link itself: a link cannot be its own parent")),
        None if names[before..].iter().any(|n| n == p) => {
            err(field, format!("{p:?} comes later in the file: a link's parent must come before it"))
        }
        None => {
            let hint = locate::nearest(p, names[..before].iter().map(|s| s.as_str()))
                .map(|n| format!("; did you mean `{n}`?"))
                .unwrap_or_default();
            err(field, format!("no link is called {p:?} (give an earlier link's name, or \"base\"){hint}"))
        }
    }
}

fn build_payload(p: &PayloadSection) -> Result<Payload> {
    let mass = positive("payload.mass", p.mass)?;
    let com = p.com.unwrap_or([0.0; 3]);
    finite("payload.com", &com)?;
    let inertia = match p.inertia {
        Some(i) => inertia("payload.inertia", i)?,
        None => Mat3::zeros(),
    };
    let volume = non_negative("payload.volume", p.volume.unwrap_or(0.0))?;
    let cob = p.cob.unwrap_or(com);
    finite("payload.cob", &cob)?;
    Ok(Payload { mass, com: vec3(com), inertia, volume, cob: vec3(cob) })
}

/// Build a fluid from its section.
pub fn build_fluid(f: &FluidSection) -> Result<Fluid> {
    fluid(f, &mut vec![])
}

fn fluid(f: &FluidSection, warnings: &mut Warnings) -> Result<Fluid> {
    let base = match f.preset.as_deref() {
        None => None,
        Some("seawater") => Some(Fluid::seawater()),
        Some("freshwater") => Some(Fluid::freshwater()),
        Some(other) => {
            return err("fluid.preset", format!("unknown preset {other:?} (expected \"seawater\" or \"freshwater\")"))
        }
    };
    let density = match (f.density, base) {
        (Some(d), _) => d,
        (None, Some(b)) => b.density,
        (None, None) => return err("fluid.density", "required, but missing (give `density` or a `preset`)"),
    };
    let density = positive("fluid.density", density)?;
    if !(500.0..=2000.0).contains(&density) {
        warn(
            warnings,
            "fluid.density",
            format!("{density} kg/m³ is not a liquid's density (sea water: 1025); check the units"),
        );
    }
    let nu = positive(
        "fluid.kinematic_viscosity",
        f.kinematic_viscosity.or(base.map(|b| b.kinematic_viscosity)).unwrap_or(Fluid::seawater().kinematic_viscosity),
    )?;
    if !(1e-7..=1e-3).contains(&nu) {
        warn(
            warnings,
            "fluid.kinematic_viscosity",
            format!("{nu:e} m²/s is outside 1e-7..1e-3 (water: about 1e-6); check the units"),
        );
    }
    let current = f.current.unwrap_or([0.0; 3]);
    finite("fluid.current", &current)?;
    Ok(Fluid { density, kinematic_viscosity: nu, current: vec3(current) })
}

/// Check that what the model derived (spatial inertias, weights, placements) stayed finite:
/// finite inputs can still overflow (a mass of 1e300 kg at 1e10 m).
fn derived_finite(model: &Model) -> Result<()> {
    for (k, (b, j)) in model.bodies.iter().zip(&model.joints).enumerate() {
        let numbers = b.inertia.iter().chain(b.net.1.iter()).chain([&b.net.0]).copied().chain(j.pre.values()).chain(j.post.values());
        if numbers.into_iter().any(|x| !x.is_finite()) {
            return err(
                format!("link[{}]", k + 1),
                "its values are too large: the link's spatial inertia or placement overflows",
            );
        }
    }
    for f in &model.frames {
        if f.placement.values().any(|x| !x.is_finite()) {
            let field = if f.name == "tool" { "tool".to_string() } else { format!("frame {:?}", f.name) };
            return err(field, "its values are too large: the placement overflows");
        }
    }
    Ok(())
}

/// Put `model` on the vehicle of a `[vehicle]` table.
fn build_vehicle(model: Model, v: &VehicleSection, warnings: &mut Warnings) -> Result<Model> {
    let name = v.name.clone().unwrap_or_else(|| "vehicle".into());
    printable("vehicle.name", &name)?;
    // the same keys as a link's, read the same way (a massless vehicle table is allowed: the
    // links welded to the base may carry the mass)
    let as_link = LinkSection {
        name: Some(name.clone()),
        joint_name: None,
        parent: None,
        joint: None,
        a: None,
        alpha: None,
        alpha_deg: None,
        d: None,
        theta: None,
        theta_deg: None,
        origin: None,
        rpy: None,
        rpy_deg: None,
        axis: None,
        mass: v.mass,
        com: v.com,
        inertia: v.inertia,
        cylinders: v.cylinders.clone(),
        lumped: v.lumped.clone(),
        volume: v.volume,
        cob: v.cob,
    };
    let link = build_link("vehicle", &name, &as_link, true, warnings)?;
    let mut thrusters = vec![];
    for (k, t) in v.thruster.iter().enumerate() {
        let field = |f: &str| format!("vehicle.thruster[{}].{f}", k + 1);
        let tname = t.name.clone().unwrap_or_else(|| format!("thruster{}", k + 1));
        printable(&field("name"), &tname)?;
        if thrusters.iter().any(|o: &Thruster| o.name == tname) {
            return err(field("name"), format!("{tname:?} is already the name of another thruster"));
        }
        finite(&field("at"), &t.at)?;
        finite(&field("direction"), &t.direction)?;
        let d = vec3(t.direction);
        if d.norm() == 0.0 {
            return err(field("direction"), "must not be zero");
        }
        let max = positive(&field("max"), t.max)?;
        let min = match t.min {
            Some(m) if m.is_finite() && m <= 0.0 => m,
            Some(m) => return err(field("min"), format!("must be finite and not positive, got {m}")),
            None => -max,
        };
        let time_constant = non_negative(&field("time_constant"), t.time_constant.unwrap_or(0.0))?;
        thrusters.push(Thruster { name: tname, position: vec3(t.at), direction: d.normalize(), min, max, time_constant });
    }
    model.on_vehicle(&name, Some(link), thrusters)
}

fn build(s: &FileSchema, warnings: &mut Warnings) -> Result<Model> {
    let convention = s.model.convention.as_deref().unwrap_or("mdh");
    if !matches!(convention, "mdh" | "dh" | "general") {
        return err(
            "model.convention",
            format!("unknown convention {convention:?} (expected \"mdh\", \"dh\" or \"general\")"),
        );
    }
    if s.link.is_empty() && s.vehicle.is_none() {
        return err("link", "the model has no links (add at least one [[link]] table)");
    }
    let gravity = match &s.model.gravity {
        None => Vec3::new(0.0, 0.0, -9.81),
        Some(GravitySpec::Magnitude(g)) => {
            let g = non_negative("model.gravity", *g)?;
            Vec3::new(0.0, 0.0, -g)
        }
        Some(GravitySpec::Vector(v)) => {
            finite("model.gravity", v)?;
            vec3(*v)
        }
    };
    // names reach messages, reports, file names and generated code: no control characters
    printable("model.name", &s.model.name)?;
    for (k, l) in s.link.iter().enumerate() {
        for (key, name) in [("name", &l.name), ("joint_name", &l.joint_name), ("parent", &l.parent)] {
            if let Some(name) = name {
                printable(&format!("link[{}].{key}", k + 1), name)?;
            }
        }
    }
    for (k, f) in s.frame.iter().enumerate() {
        printable(&format!("frame[{}].name", k + 1), &f.name)?;
    }
    let names: Vec<String> =
        s.link.iter().enumerate().map(|(k, l)| l.name.clone().unwrap_or_else(|| format!("link{}", k + 1))).collect();
    let mut specs = vec![];
    for (k, l) in s.link.iter().enumerate() {
        if let Some(name) = &l.name {
            if name == "base" || name == "tool" {
                return err(format!("link[{}].name", k + 1), format!("{name:?} is reserved (the base, the tool frame)"));
            }
            if let Some(first) = s.link[..k].iter().position(|o| o.name.as_ref() == Some(name)) {
                return err(
                    format!("link[{}].name", k + 1),
                    format!("{name:?} is already the name of link[{}]", first + 1),
                );
            }
        }
        let parent = parent_of(&format!("link[{}].parent", k + 1), &l.parent, &names, k, k.checked_sub(1))?;
        let joint = build_joint(convention, k + 1, l)?;
        if let Some(first) = specs.iter().position(|o: &LinkSpec| o.joint.name == joint.name) {
            let field = if l.joint_name.is_some() { "joint_name" } else { "name" };
            return err(
                format!("link[{}].{field}", k + 1),
                format!("{:?} is already the name of link[{}]'s joint", joint.name, first + 1),
            );
        }
        let link = build_link(&format!("link[{}]", k + 1), &format!("link{}", k + 1), l, joint.kind == JointKind::Fixed, warnings)?;
        specs.push(LinkSpec { joint, link, parent });
    }
    let last = s.link.len().checked_sub(1);
    let mut frames = vec![];
    if let Some(t) = &s.tool {
        let parent = parent_of("tool.parent", &t.parent, &names, names.len(), last)?;
        frames.push(FrameSpec { name: "tool".into(), parent, placement: build_frame("tool", convention, &tool_frame(t))? });
    }
    for (k, f) in s.frame.iter().enumerate() {
        let field = format!("frame[{}]", k + 1);
        if f.name == "base" || f.name == "tool" {
            return err(format!("{field}.name"), format!("{:?} is reserved (the base, the tool frame)", f.name));
        }
        if let Some(j) = names.iter().position(|n| *n == f.name) {
            return err(format!("{field}.name"), format!("{:?} is already the name of link[{}]", f.name, j + 1));
        }
        if let Some(j) = s.frame[..k].iter().position(|o| o.name == f.name) {
            return err(format!("{field}.name"), format!("{:?} is already the name of frame[{}]", f.name, j + 1));
        }
        let parent = parent_of(&format!("{field}.parent"), &f.parent, &names, names.len(), last)?;
        frames.push(FrameSpec { name: f.name.clone(), parent, placement: build_frame(&field, convention, f)? });
    }
    let payload = match &s.payload {
        Some(p) => {
            let frame = p.frame.clone().unwrap_or_else(|| "tool".into());
            let known = frame == "tool" || names.contains(&frame) || s.frame.iter().any(|f| f.name == frame);
            if !known {
                return err("payload.frame", format!("no link or frame is called {frame:?}"));
            }
            Some((build_payload(p)?, frame))
        }
        None => None,
    };
    let mut fluid = s.fluid.as_ref().map(|f| fluid(f, warnings)).transpose()?;
    // a base mounted in the world: gravity and the current are the world's, the engine's are
    // the base frame's, g_base = Rᵀ g_world
    let mut gravity = gravity;
    let mount = match &s.base {
        Some(b) => {
            if let Some(p) = b.xyz {
                finite("base.xyz", &p)?;
            }
            let x = general_pose("base", b.xyz, b.rpy, b.rpy_deg)?;
            gravity = x.rotation().transpose() * gravity;
            if let Some(f) = fluid.as_mut() {
                f.current = x.rotation().transpose() * f.current;
            }
            x
        }
        None => Pose::identity(),
    };
    if let (Some(_), Some(_)) = (&s.vehicle, &s.base) {
        return err("base", "a vehicle floats: leave out [base] (its pose in the world is the state q[0:7])");
    }
    let mut model = Model::tree(&s.model.name, specs, frames, payload, gravity, fluid)?;
    model.mount = mount;
    if let Some(v) = &s.vehicle {
        model = build_vehicle(model, v, warnings)?;
    } else if model.dof() == 0 {
        return err("link", "a model needs at least one moving joint (every link is fixed)");
    }
    derived_finite(&model)?;
    if let Some(sim) = &s.simulation {
        sim.check_in_model_file(&model)?;
    }
    Ok(model)
}

#[cfg(test)]
mod tests;
