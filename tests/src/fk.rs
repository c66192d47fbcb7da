//! Forward kinematics of a rig file in plain `f64`, read with `toml` alone: each joint's
//! position in object space for given joint angles, so that a test can check where a pose
//! puts a joint without core's `f32` forward kinematics. A joint's matrix is its translation
//! times its rotation (Euler angles in degrees, the rig's order: `xyz` is Rx·Ry·Rz); scales
//! are not modelled (a rig file that has one panics here, as the reference does on what it
//! cannot model).

use serde::Deserialize;
use std::path::Path;

type M3 = [[f64; 3]; 3];

#[derive(Deserialize)]
struct File {
    euler_order: Option<String>,
    angle_unit: Option<String>,
    joints: Vec<JointFile>,
}

#[derive(Deserialize)]
struct JointFile {
    name: String,
    parent: Option<String>,
    rotate: Option<[f64; 3]>,
    scale: Option<[f64; 3]>,
    translate: Option<[f64; 3]>,
}

/// The joints of a rig file: names, parents, base translations and rotations (degrees).
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    names: Vec<String>,
    parents: Vec<Option<usize>>,
    translate: Vec<[f64; 3]>,
    rotate_deg: Vec<[f64; 3]>,
    order: [usize; 3],
}

fn rot(axis: usize, deg: f64) -> M3 {
    let (s, c) = deg.to_radians().sin_cos();
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

fn mul(a: &M3, b: &M3) -> M3 {
    let mut o = [[0.0; 3]; 3];
    for (r, row) in o.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[r][k] * b[k][c]).sum();
        }
    }
    o
}

impl Skeleton {
    /// Reads the rig file at `path`.
    ///
    /// # Panics
    ///
    /// When the file cannot be read or parsed, a parent is unknown or comes after its
    /// child, or a joint has a scale.
    pub fn load(path: &Path) -> Skeleton {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let file: File =
            toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let to_deg = match file.angle_unit.as_deref() {
            Some("rad" | "radians") => f64::to_degrees,
            _ => |v: f64| v,
        };
        let order = match file.euler_order.as_deref().unwrap_or("xyz") {
            "xyz" => [0, 1, 2],
            "yzx" => [1, 2, 0],
            "zxy" => [2, 0, 1],
            "yxz" => [1, 0, 2],
            "xzy" => [0, 2, 1],
            "zyx" => [2, 1, 0],
            other => panic!("{}: Euler order {other}", path.display()),
        };
        let mut s = Skeleton {
            names: Vec::new(),
            parents: Vec::new(),
            translate: Vec::new(),
            rotate_deg: Vec::new(),
            order,
        };
        for j in &file.joints {
            assert!(
                j.scale.is_none(),
                "{}: {} has a scale",
                path.display(),
                j.name
            );
            let parent = j.parent.as_ref().map(|p| s.index(p));
            s.names.push(j.name.clone());
            s.parents.push(parent);
            s.translate.push(j.translate.unwrap_or([0.0; 3]));
            s.rotate_deg.push(j.rotate.unwrap_or([0.0; 3]).map(to_deg));
        }
        s
    }

    /// The index of joint `name`.
    ///
    /// # Panics
    ///
    /// When there is no such joint (yet).
    pub fn index(&self, name: &str) -> usize {
        self.names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no joint {name}"))
    }

    /// Every joint's object-space position with `deltas` (joint, axis 0..3, degrees) added
    /// to the base rotations.
    pub fn positions(&self, deltas: &[(usize, usize, f64)]) -> Vec<[f64; 3]> {
        let mut frames: Vec<(M3, [f64; 3])> = Vec::with_capacity(self.names.len());
        for i in 0..self.names.len() {
            let mut angles = self.rotate_deg[i];
            for &(j, axis, d) in deltas {
                if j == i {
                    angles[axis] += d;
                }
            }
            let local = self.order.iter().fold(
                [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                |m, &a| mul(&m, &rot(a, angles[a])),
            );
            let t = self.translate[i];
            let frame = match self.parents[i] {
                None => (local, t),
                Some(p) => {
                    let (r, o) = frames[p];
                    let d = [0, 1, 2].map(|k| r[k][0] * t[0] + r[k][1] * t[1] + r[k][2] * t[2]);
                    (mul(&r, &local), [o[0] + d[0], o[1] + d[1], o[2] + d[2]])
                }
            };
            frames.push(frame);
        }
        frames.into_iter().map(|(_, p)| p).collect()
    }
}
