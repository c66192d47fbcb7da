//! Layers in rig files: a clip may name a second clip that plays on top of it, added to its
//! pose or taking some joints over (core's [`armature_core::layer`]):
//!
//! ```toml
//! [[clips]]
//! name = "look_and_wave"
//! keyframes = [{ pose = "look_left", duration = 1.0 }, { pose = "look_right", duration = 1.0 }]
//! layer = { clip = "wave", blend = "mask", joints = ["joint3"] }   # the forearm and hand wave
//! # layer = { clip = "wave", blend = "additive", weight = 0.5 }    # half the wave, everywhere
//! ```
//!
//! - `clip`: the clip the layer plays, any clip of the file (its own layer is not played:
//!   layers do not nest);
//! - `blend`: `"additive"` (the layer's change from the base pose, added) or `"mask"` (the
//!   layer's pose replaces the clip's, by the weight);
//! - `weight`: 0 to 1, default 1;
//! - `joints`: the joints the layer weighs on, each with everything below it (default: every
//!   joint); the others keep the clip's pose.
//!
//! This file is the whole of the syntax: the schema's `ClipFile` carries an optional
//! [`LayerFile`], the loader hands every clip's to [`layers`] and keeps the result in
//! [`Rig::layers`](super::Rig::layers). It knows the loader only through the error maker
//! it is given, so it reads the same under any layout of the loader.

use super::{Rig, RigError, MAX_JOINTS};
use armature_core::clip::ClipIndex;
use armature_core::hierarchy::{Hierarchy, NodeIndex};
use armature_core::layer::{LayerBlend, LayerSpec};
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

/// A clip's `layer = { ... }`, as the file has it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LayerFile {
    clip: Spanned<String>,
    blend: Spanned<String>,
    weight: Option<Spanned<f64>>,
    joints: Option<Spanned<Vec<Spanned<String>>>>,
}

/// Every clip's layer, checked, in clip order: `clips` lists each clip's name and layer
/// (all the file's clips, so a layer may name a later one), `hierarchy` the rig's joints,
/// and `err` makes the loader's error for a span of the file.
pub(super) fn layers(
    clips: &[(&str, Option<&LayerFile>)],
    hierarchy: &Hierarchy<MAX_JOINTS>,
    err: &dyn Fn(Range<usize>, String) -> RigError,
) -> Result<Vec<Option<LayerSpec<MAX_JOINTS>>>, RigError> {
    clips
        .iter()
        .map(|(name, layer)| {
            layer
                .map(|l| one(name, l, clips, hierarchy, err))
                .transpose()
        })
        .collect()
}

fn one(
    name: &str,
    layer: &LayerFile,
    clips: &[(&str, Option<&LayerFile>)],
    hierarchy: &Hierarchy<MAX_JOINTS>,
    err: &dyn Fn(Range<usize>, String) -> RigError,
) -> Result<LayerSpec<MAX_JOINTS>, RigError> {
    let target = layer.clip.get_ref();
    let clip = clips
        .iter()
        .position(|(n, _)| n == target)
        .and_then(|i| u16::try_from(i).ok())
        .ok_or_else(|| {
            err(
                layer.clip.span(),
                format!("clip '{name}': its layer names unknown clip '{target}'"),
            )
        })?;
    let blend = match layer.blend.get_ref().as_str() {
        "additive" => LayerBlend::Additive,
        "mask" => LayerBlend::Masked,
        other => {
            return Err(err(
                layer.blend.span(),
                format!("clip '{name}': unknown layer blend '{other}' (one of 'additive', 'mask')"),
            ))
        }
    };
    let weight = match &layer.weight {
        None => 1.0,
        Some(w) => {
            let v = *w.get_ref();
            if !(0.0..=1.0).contains(&v) {
                return Err(err(
                    w.span(),
                    format!("clip '{name}': layer weight {v} is not in 0..=1"),
                ));
            }
            v as f32
        }
    };
    let mut spec = LayerSpec::new(ClipIndex(clip), blend, 0.0);
    let count = hierarchy.count();
    match &layer.joints {
        None => spec.joint_weights[..count].fill(weight),
        Some(joints) => {
            if joints.get_ref().is_empty() {
                return Err(err(
                    joints.span(),
                    format!("clip '{name}': the layer's joints list is empty (leave it out for every joint)"),
                ));
            }
            for joint in joints.get_ref() {
                let top = hierarchy.index_of(joint.get_ref()).ok_or_else(|| {
                    err(
                        joint.span(),
                        format!(
                            "clip '{name}': the layer names unknown joint '{}'",
                            joint.get_ref()
                        ),
                    )
                })?;
                for (j, w) in spec.joint_weights[..count].iter_mut().enumerate() {
                    let node = NodeIndex(j as u16);
                    if node == top || hierarchy.is_descendant(node, top) {
                        *w = weight;
                    }
                }
            }
        }
    }
    Ok(spec)
}

impl Rig {
    /// The layer the clip `clip` plays on top of itself, if its rig file gives one.
    pub fn layer(&self, clip: ClipIndex) -> Option<LayerSpec<MAX_JOINTS>> {
        self.layers.get(clip.get()).copied().flatten()
    }
}
