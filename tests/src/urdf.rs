//! An independent reference for URDF forward kinematics, in plain `f64`, written from the
//! URDF specification rather than from armature's importer: every joint moves its child
//! link by `T(xyz) · R(rpy) · M(axis, q)`, with `R(rpy) = Rz(yaw) · Ry(pitch) · Rx(roll)`,
//! `M` a rotation by q about the normalised axis (revolute, continuous; Rodrigues' formula)
//! or a translation by q along it (prismatic), and the identity for fixed joints. The root
//! link's frame is the world.
//!
//! The file is read with `roxmltree` directly: links' children, joints' `origin`, `axis`,
//! `limit`, `parent` and `child`. Like the rest of this crate it panics, naming what is
//! wrong, on a file it cannot model: it is a fixture for well-formed test files.

use std::collections::HashMap;
use std::path::Path;

/// The servos LeRobot gives the Koch v1.1 follower (IDs 1..6; XL430-W250 for 1 and 2,
/// XL330-M288 for 3..6), as `--servo` options: the shipped rig is made with them.
pub const KOCH_SERVOS: [&str; 6] = [
    "joint_1=1:XL430-W250",
    "joint_2=2:XL430-W250",
    "joint_3=3:XL330-M288",
    "joint_4=4:XL330-M288",
    "joint_5=5:XL330-M288",
    "joint_6=6:XL330-M288",
];

/// A 3-vector.
pub type V3 = [f64; 3];
/// A rotation, row-major.
pub type M3 = [[f64; 3]; 3];

/// One joint as the URDF states it.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfJoint {
    /// Its name.
    pub name: String,
    /// `revolute`, `continuous`, `prismatic` or `fixed`.
    pub kind: String,
    /// The parent link.
    pub parent: String,
    /// The child link.
    pub child: String,
    /// Origin translation.
    pub xyz: V3,
    /// Origin roll, pitch, yaw.
    pub rpy: V3,
    /// The axis, normalised.
    pub axis: V3,
    /// `lower` and `upper`, when the joint has a `<limit>` (revolute, prismatic).
    pub limit: Option<(f64, f64)>,
}

impl UrdfJoint {
    /// True for joints that move.
    pub fn is_movable(&self) -> bool {
        self.kind != "fixed"
    }

    /// The range a random position is drawn from: the limits, or a turn either way for a
    /// joint without them.
    pub fn range(&self) -> (f64, f64) {
        match (self.kind.as_str(), self.limit) {
            ("continuous", _) | (_, None) => (-std::f64::consts::PI, std::f64::consts::PI),
            (_, Some(l)) => l,
        }
    }
}

/// A URDF's joints and its forward kinematics.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfChain {
    /// The joints in file order.
    pub joints: Vec<UrdfJoint>,
}

fn mul(a: &M3, b: &M3) -> M3 {
    let mut o = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            o[r][c] = (0..3).map(|k| a[r][k] * b[k][c]).sum();
        }
    }
    o
}

fn apply(a: &M3, v: V3) -> V3 {
    [0, 1, 2].map(|r| a[r][0] * v[0] + a[r][1] * v[1] + a[r][2] * v[2])
}

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn rpy_matrix(rpy: V3) -> M3 {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
    let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
    let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
    mul(&mul(&rz, &ry), &rx)
}

/// The rotation by `t` about the unit vector `n` (Rodrigues).
pub fn axis_angle(n: V3, t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    let k = [[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]];
    let k2 = mul(&k, &k);
    let mut o = [[0.0; 3]; 3];
    for r in 0..3 {
        for col in 0..3 {
            let id = if r == col { 1.0 } else { 0.0 };
            o[r][col] = id + s * k[r][col] + (1.0 - c) * k2[r][col];
        }
    }
    o
}

fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn numbers(text: &str, what: &str) -> V3 {
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|t| t.parse().unwrap_or_else(|_| panic!("{what}: {t}")))
        .collect();
    v.try_into().unwrap_or_else(|_| panic!("{what}: {text}"))
}

impl UrdfChain {
    /// Reads a URDF file.
    pub fn load(path: &Path) -> UrdfChain {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        UrdfChain::from_text(&text)
    }

    /// Reads URDF text.
    pub fn from_text(text: &str) -> UrdfChain {
        let doc = roxmltree::Document::parse(text).expect("well-formed XML");
        let joints = doc
            .root_element()
            .children()
            .filter(|n| n.is_element() && n.tag_name().name() == "joint")
            .map(|j| {
                let name = j.attribute("name").expect("joint name").to_string();
                let link = |tag: &str| {
                    child(j, tag)
                        .and_then(|n| n.attribute("link"))
                        .unwrap_or_else(|| panic!("joint {name}: <{tag}>"))
                        .to_string()
                };
                let origin = child(j, "origin");
                let vec = |attr: &str| {
                    origin
                        .and_then(|o| o.attribute(attr))
                        .map_or([0.0; 3], |t| numbers(t, &name))
                };
                let axis = child(j, "axis")
                    .and_then(|a| a.attribute("xyz"))
                    .map_or([1.0, 0.0, 0.0], |t| numbers(t, &name));
                let len = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
                let limit = child(j, "limit").map(|l| {
                    let b = |a: &str| l.attribute(a).map_or(0.0, |t| t.trim().parse().unwrap());
                    (b("lower"), b("upper"))
                });
                UrdfJoint {
                    kind: j.attribute("type").expect("joint type").to_string(),
                    parent: link("parent"),
                    child: link("child"),
                    xyz: vec("xyz"),
                    rpy: vec("rpy"),
                    axis: if len > 0.0 {
                        axis.map(|x| x / len)
                    } else {
                        axis
                    },
                    limit,
                    name,
                }
            })
            .collect();
        UrdfChain { joints }
    }

    /// The joints that move.
    pub fn movable(&self) -> impl Iterator<Item = &UrdfJoint> {
        self.joints.iter().filter(|j| j.is_movable())
    }

    /// Every joint's frame (its child link's) in the frame of `root` (the URDF's root link
    /// when `None`), for joint positions `q` by joint name (missing ones are 0). Joints not
    /// below `root` are left out.
    pub fn frames(
        &self,
        q: &HashMap<String, f64>,
        root: Option<&str>,
    ) -> HashMap<String, (M3, V3)> {
        let by_child: HashMap<&str, &UrdfJoint> =
            self.joints.iter().map(|j| (j.child.as_str(), j)).collect();
        let mut out = HashMap::new();
        for j in &self.joints {
            // The chain from the root down to this joint.
            let mut chain = vec![j];
            let mut top = j.parent.as_str();
            while Some(top) != root {
                match by_child.get(top) {
                    Some(p) => {
                        chain.push(p);
                        top = p.parent.as_str();
                    }
                    None => break,
                }
            }
            if root.is_some() && Some(top) != root {
                continue;
            }
            let mut r: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            let mut p: V3 = [0.0; 3];
            for link in chain.iter().rev() {
                p = add(p, apply(&r, link.xyz));
                r = mul(&r, &rpy_matrix(link.rpy));
                let qi = q.get(&link.name).copied().unwrap_or(0.0);
                match link.kind.as_str() {
                    "revolute" | "continuous" => r = mul(&r, &axis_angle(link.axis, qi)),
                    "prismatic" => p = add(p, apply(&r, link.axis.map(|x| x * qi))),
                    _ => {}
                }
            }
            out.insert(j.name.clone(), (r, p));
        }
        out
    }

    /// Every joint's position, as [`UrdfChain::frames`].
    pub fn positions(&self, q: &HashMap<String, f64>, root: Option<&str>) -> HashMap<String, V3> {
        self.frames(q, root)
            .into_iter()
            .map(|(k, (_, p))| (k, p))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_two_link_arm_by_hand() {
        // A shoulder about z at the origin, an elbow about -y 1 m out along x, turned a
        // quarter about x, and a tool 0.5 m beyond it.
        let urdf = r#"<robot name="t">
            <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
            <joint name="s" type="revolute"><parent link="a"/><child link="b"/>
              <axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
            <joint name="e" type="revolute"><parent link="b"/><child link="c"/>
              <origin xyz="1 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 -1 0"/></joint>
            <joint name="t" type="fixed"><parent link="c"/><child link="d"/>
              <origin xyz="0.5 0 0"/></joint>
        </robot>"#;
        let chain = UrdfChain::from_text(urdf);
        let q: HashMap<String, f64> =
            [("s".into(), std::f64::consts::FRAC_PI_2), ("e".into(), 0.5)]
                .into_iter()
                .collect();
        let p = chain.positions(&q, None);
        // After the shoulder, x points along world y: the elbow is at (0, 1, 0).
        let e = p["e"];
        assert!(e[0].abs() < 1e-12 && (e[1] - 1.0).abs() < 1e-12 && e[2].abs() < 1e-12);
        // The elbow's x is world y (the shoulder's turn), its axis -y is world -z (the
        // quarter turn about x takes y to z): turning 0.5 about -z takes world y towards +x.
        let t = p["t"];
        let want = [0.5 * 0.5f64.sin(), 1.0 + 0.5 * 0.5f64.cos(), 0.0];
        for i in 0..3 {
            assert!((t[i] - want[i]).abs() < 1e-12, "{t:?} {want:?}");
        }
    }
}
