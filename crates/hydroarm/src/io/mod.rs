//! The model file (TOML, schema v1 — `docs/model-file.md`): parsed with serde, validated
//! with errors that name the file, the field, its line and the fault.
//!
//! A model file is data: nothing in it is evaluated.

mod locate;
mod schema;

use std::path::Path;

use crate::error::{Error, Result};
use crate::hydro::{Cylinder, DragCoefficient, Fluid};
use crate::model::{Joint, JointKind, Link, Model, Payload};
use crate::spatial::{Mat3, Pose, Vec3};

pub use schema::{CdSpec, CylinderSection, FileSchema, FluidSection, GravitySpec, LinkSection, PayloadSection, ToolSection};

/// Built-in example models, by name: `(name, TOML text)`.
pub const BUILTIN: &[(&str, &str)] = &[("lin2010", include_str!("../../../../examples/lin2010.toml"))];

/// The text and the file label of a built-in name or a path: a name without a path
/// separator or `.toml` that is not an existing file is looked up among the built-ins.
pub fn read_source(name_or_path: &str) -> Result<(String, String)> {
    let p = Path::new(name_or_path);
    if p.exists() || name_or_path.contains('/') || name_or_path.ends_with(".toml") {
        let file = p.display().to_string();
        let text = std::fs::read_to_string(p).map_err(|e| Error::Model {
            file: file.clone(),
            line: None,
            field: String::new(),
            message: format!("cannot read: {e}"),
        })?;
        return Ok((text, file));
    }
    match BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        Some((n, text)) => Ok((text.to_string(), format!("<builtin {n}>"))),
        None => {
            let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
            Err(Error::Model {
                file: name_or_path.into(),
                line: None,
                field: String::new(),
                message: format!("no such file, and not a built-in model (built-in: {})", names.join(", ")),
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

/// Parse and validate model-file text; `file` names it in errors.
pub fn load_str(text: &str, file: &str) -> Result<Model> {
    let schema: FileSchema = toml::from_str(text).map_err(|e| locate::toml_error(text, file, &e))?;
    build(&schema, text).map_err(|e| match e {
        Error::Model { field, message, .. } => {
            Error::Model { file: file.into(), line: locate::field_line(text, &field), field, message }
        }
        other => other,
    })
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
        (Some(_), Some(_)) => err(format!("{prefix}.{key}"), format!("give `{key}` (rad) or `{key}_deg`, not both")),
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
/// moments obeying the triangle inequality.
fn inertia(field: &str, m: [[f64; 3]; 3]) -> Result<Mat3> {
    finite(field, &m.concat())?;
    let i = Mat3::from_fn(|r, c| m[r][c]);
    let scale = i.abs().max().max(f64::MIN_POSITIVE);
    if (i - i.transpose()).abs().max() > 1e-9 * scale {
        return err(field, "must be symmetric");
    }
    let eig = i.symmetric_eigen().eigenvalues;
    let (e0, e1, e2) = (eig[0], eig[1], eig[2]);
    if eig.min() <= 0.0 {
        return err(field, format!("must be positive definite (principal moments {e0:.4e}, {e1:.4e}, {e2:.4e})"));
    }
    let tol = 1e-9 * scale;
    if e0 > e1 + e2 + tol || e1 > e0 + e2 + tol || e2 > e0 + e1 + tol {
        return err(
            field,
            format!("principal moments {e0:.4e}, {e1:.4e}, {e2:.4e} break the triangle inequality (no real body has them)"),
        );
    }
    Ok(i)
}

fn joint_kind(field: &str, kind: &Option<String>) -> Result<JointKind> {
    match kind.as_deref() {
        None | Some("revolute") => Ok(JointKind::Revolute),
        Some("prismatic") => Ok(JointKind::Prismatic),
        Some(other) => err(field, format!("unknown joint type \"{other}\" (expected \"revolute\" or \"prismatic\")")),
    }
}

/// The placement of a general joint: `origin`, then `rpy` (roll-pitch-yaw, `Rz(y) Ry(p) Rx(r)`).
fn general_pose(prefix: &str, origin: Option<[f64; 3]>, rpy: Option<[f64; 3]>, rpy_deg: Option<[f64; 3]>) -> Result<Pose> {
    let o = origin.unwrap_or([0.0; 3]);
    finite(&format!("{prefix}.origin"), &o)?;
    let rpy = match (rpy, rpy_deg) {
        (Some(_), Some(_)) => return err(format!("{prefix}.rpy"), "give `rpy` (rad) or `rpy_deg`, not both"),
        (Some(r), None) => r,
        (None, Some(d)) => [d[0].to_radians(), d[1].to_radians(), d[2].to_radians()],
        (None, None) => [0.0; 3],
    };
    finite(&format!("{prefix}.rpy"), &rpy)?;
    let r = Pose::rot_axis(&Vec3::z(), rpy[2])
        .then(&Pose::rot_axis(&Vec3::y(), rpy[1]))
        .then(&Pose::rot_axis(&Vec3::x(), rpy[0]));
    Ok(Pose { r: r.r, p: vec3(o) })
}

/// Which row-convention keys a section used, for the "neither convention" check.
fn uses_dh(l: &LinkSection) -> bool {
    l.a.is_some() || l.alpha.is_some() || l.alpha_deg.is_some() || l.d.is_some() || l.theta.is_some() || l.theta_deg.is_some()
}

fn uses_general(l: &LinkSection) -> bool {
    l.origin.is_some() || l.rpy.is_some() || l.rpy_deg.is_some() || l.axis.is_some()
}

fn build_joint(convention: &str, i: usize, l: &LinkSection) -> Result<Joint> {
    let prefix = format!("link[{i}]");
    let name = l.name.clone().unwrap_or_else(|| format!("joint{i}"));
    let kind = joint_kind(&format!("{prefix}.joint"), &l.joint)?;
    match convention {
        "mdh" | "dh" => {
            if uses_general(l) {
                return err(
                    format!("{prefix}.origin"),
                    format!("`origin`/`rpy`/`axis` belong to convention \"general\", this model is \"{convention}\""),
                );
            }
            let a = l.a.unwrap_or(0.0);
            let d = l.d.unwrap_or(0.0);
            finite(&format!("{prefix}.a"), &[a])?;
            finite(&format!("{prefix}.d"), &[d])?;
            let alpha = angle(&prefix, "alpha", l.alpha, l.alpha_deg)?;
            let theta = angle(&prefix, "theta", l.theta, l.theta_deg)?;
            Ok(if convention == "mdh" {
                Joint::mdh(&name, kind, a, alpha, d, theta)
            } else {
                Joint::dh(&name, kind, a, alpha, d, theta)
            })
        }
        _ => {
            if uses_dh(l) {
                return err(
                    format!("{prefix}.a"),
                    "D-H keys (a, alpha, d, theta) belong to convention \"mdh\" or \"dh\", this model is \"general\"",
                );
            }
            let pre = general_pose(&prefix, l.origin, l.rpy, l.rpy_deg)?;
            let axis = vec3(l.axis.unwrap_or([0.0, 0.0, 1.0]));
            finite(&format!("{prefix}.axis"), axis.as_slice())?;
            if axis.norm() < 1e-12 {
                return err(format!("{prefix}.axis"), "must not be zero");
            }
            Ok(Joint::general(&name, kind, pre, axis, 0.0, Pose::identity()))
        }
    }
}

fn build_cylinder(field: &str, c: &CylinderSection, warnings: &mut Vec<String>) -> Result<Cylinder> {
    finite(&format!("{field}.from"), &c.from)?;
    finite(&format!("{field}.to"), &c.to)?;
    let (from, to) = (vec3(c.from), vec3(c.to));
    let length = (to - from).norm();
    if length <= 1e-9 {
        return err(format!("{field}.to"), "the cylinder has zero length (`to` equals `from`)");
    }
    let diameter = positive(&format!("{field}.diameter"), c.diameter)?;
    let cd = match &c.cd {
        None => DragCoefficient::Fixed(Cylinder::DEFAULT_CD),
        Some(CdSpec::Value(v)) => {
            let v = non_negative(&format!("{field}.cd"), *v)?;
            if v > 3.0 {
                warnings.push(format!("{field}.cd = {v} is outside the usual range 0..3 for a cylinder"));
            }
            DragCoefficient::Fixed(v)
        }
        Some(CdSpec::Rule(s)) if s == "dnv" => DragCoefficient::Dnv,
        Some(CdSpec::Rule(s)) => {
            return err(format!("{field}.cd"), format!("expected a number or \"dnv\", got \"{s}\""));
        }
    };
    let ca = non_negative(&format!("{field}.ca"), c.ca.unwrap_or(Cylinder::DEFAULT_CA))?;
    if ca > 2.0 {
        warnings.push(format!("{field}.ca = {ca} is outside the usual range 0..2 for a cylinder"));
    }
    let cf = non_negative(&format!("{field}.cf"), c.cf.unwrap_or(0.0))?;
    if cf > 0.1 {
        warnings.push(format!("{field}.cf = {cf} is large for skin friction (typically < 0.01)"));
    }
    Ok(Cylinder::new(from, to, diameter, cd, ca, cf))
}

fn build_link(i: usize, l: &LinkSection, warnings: &mut Vec<String>) -> Result<Link> {
    let prefix = format!("link[{i}]");
    let name = l.name.clone().unwrap_or_else(|| format!("link{i}"));
    let mass = positive(&format!("{prefix}.mass"), l.mass)?;
    let com = l.com.unwrap_or([0.0; 3]);
    finite(&format!("{prefix}.com"), &com)?;
    let inertia = inertia(&format!("{prefix}.inertia"), l.inertia)?;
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
    // the centre of mass (and buoyancy) should lie near the link's geometry
    if !link.cylinders.is_empty() {
        let reach = link
            .cylinders
            .iter()
            .map(|c| c.from.norm().max(c.to.norm()) + c.diameter)
            .fold(0.0, f64::max);
        for (what, p) in [("com", link.com), ("cob", link.cob)] {
            if p.norm() > 2.0 * reach + 0.05 {
                warnings.push(format!(
                    "{prefix}.{what} = [{:.3}, {:.3}, {:.3}] lies far outside the link's cylinders",
                    p[0], p[1], p[2]
                ));
            }
        }
    }
    Ok(link)
}

fn build_tool(convention: &str, t: &ToolSection) -> Result<Pose> {
    match convention {
        "mdh" | "dh" => {
            if t.origin.is_some() || t.rpy.is_some() || t.rpy_deg.is_some() {
                return err("tool.origin", format!("`origin`/`rpy` belong to convention \"general\", this model is \"{convention}\""));
            }
            let a = t.a.unwrap_or(0.0);
            let d = t.d.unwrap_or(0.0);
            finite("tool.a", &[a])?;
            finite("tool.d", &[d])?;
            let alpha = angle("tool", "alpha", t.alpha, t.alpha_deg)?;
            let theta = angle("tool", "theta", t.theta, t.theta_deg)?;
            let j = if convention == "mdh" {
                Joint::mdh("tool", JointKind::Revolute, a, alpha, d, theta)
            } else {
                Joint::dh("tool", JointKind::Revolute, a, alpha, d, theta)
            };
            Ok(j.placement(0.0))
        }
        _ => {
            if t.a.is_some() || t.alpha.is_some() || t.alpha_deg.is_some() || t.d.is_some() || t.theta.is_some() || t.theta_deg.is_some() {
                return err("tool.a", "D-H keys belong to convention \"mdh\" or \"dh\", this model is \"general\"");
            }
            general_pose("tool", t.origin, t.rpy, t.rpy_deg)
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
    let base = match f.preset.as_deref() {
        None => None,
        Some("seawater") => Some(Fluid::seawater()),
        Some("freshwater") => Some(Fluid::freshwater()),
        Some(other) => return err("fluid.preset", format!("unknown preset \"{other}\" (expected \"seawater\" or \"freshwater\")")),
    };
    let density = match (f.density, base) {
        (Some(d), _) => d,
        (None, Some(b)) => b.density,
        (None, None) => return err("fluid.density", "missing (give `density` or a `preset`)"),
    };
    let density = positive("fluid.density", density)?;
    let nu = positive(
        "fluid.kinematic_viscosity",
        f.kinematic_viscosity.or(base.map(|b| b.kinematic_viscosity)).unwrap_or(Fluid::seawater().kinematic_viscosity),
    )?;
    let current = f.current.unwrap_or([0.0; 3]);
    finite("fluid.current", &current)?;
    Ok(Fluid { density, kinematic_viscosity: nu, current: vec3(current) })
}

fn build(s: &FileSchema, _text: &str) -> Result<Model> {
    let convention = s.model.convention.as_deref().unwrap_or("mdh");
    if !matches!(convention, "mdh" | "dh" | "general") {
        return err("model.convention", format!("unknown convention \"{convention}\" (expected \"mdh\", \"dh\" or \"general\")"));
    }
    if s.link.is_empty() {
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
    let mut warnings = vec![];
    let mut joints = vec![];
    let mut links = vec![];
    for (k, l) in s.link.iter().enumerate() {
        joints.push(build_joint(convention, k + 1, l)?);
        links.push(build_link(k + 1, l, &mut warnings)?);
    }
    let tool = match &s.tool {
        Some(t) => build_tool(convention, t)?,
        None => Pose::identity(),
    };
    let payload = s.payload.as_ref().map(build_payload).transpose()?;
    let fluid = s.fluid.as_ref().map(build_fluid).transpose()?;
    let name = s.model.name.clone();
    let mut model = Model::new(&name, joints, links, tool, payload, gravity, fluid)?;
    model.warnings = warnings;
    Ok(model)
}

#[cfg(test)]
mod tests;
