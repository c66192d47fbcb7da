//! Clips: their keyframes (pose names and durations) and terminus actions, checked and
//! built into the keyframe pool and the clip pool.

use super::load::Loader;
use super::schema::RigFile;
use super::{RigError, MAX_CLIPS, MAX_KEYFRAMES};
use armature_core::clip::{
    ClipIndex, ClipPool, ClipSpec, KeyframeIndex, KeyframePool, TerminusAction,
};
use armature_core::hierarchy::NAME_CAPACITY;
use armature_core::pool::PoseIndex;
use std::ops::Range;
use toml::Spanned;

/// One clip, checked: its keyframes and terminus actions, and its name's span for errors.
pub(super) struct ClipPlan {
    name: String,
    span: Range<usize>,
    first: KeyframeIndex,
    last: KeyframeIndex,
    forward: TerminusAction,
    reverse: TerminusAction,
}

impl Loader<'_> {
    fn terminus(
        &self,
        s: Option<&Spanned<String>>,
        clip_names: &[&str],
    ) -> Result<TerminusAction, RigError> {
        let Some(s) = s else {
            return Ok(TerminusAction::Loop);
        };
        let v = s.get_ref().as_str();
        match v {
            "loop" => Ok(TerminusAction::Loop),
            "stop" => Ok(TerminusAction::Stop),
            "ping-pong" | "pingpong" | "ping_pong" => Ok(TerminusAction::PingPong),
            _ => {
                if let Some(target) = v.strip_prefix("play:") {
                    if let Some(i) = clip_names.iter().position(|n| *n == target) {
                        return Ok(TerminusAction::Play(ClipIndex(i as u16)));
                    }
                    return Err(self.err(
                        s.span(),
                        format!("terminus action '{v}' names unknown clip '{target}'"),
                    ));
                }
                Err(self.err(
                    s.span(),
                    format!(
                        "unknown terminus action '{v}' (one of 'loop', 'stop', 'ping-pong', 'play:CLIP')"
                    ),
                ))
            }
        }
    }

    /// The keyframe pool (not leaked yet) and each clip's keyframes and terminus actions.
    pub(super) fn clips(
        &self,
        file: &RigFile,
        pose_names: &[String],
    ) -> Result<(KeyframePool<MAX_KEYFRAMES>, Vec<ClipPlan>), RigError> {
        if file.clips.len() > MAX_CLIPS {
            return Err(self.err(
                file.clips[MAX_CLIPS].name.span(),
                format!("too many clips: {} (at most {MAX_CLIPS})", file.clips.len()),
            ));
        }
        let clip_names: Vec<&str> = file
            .clips
            .iter()
            .map(|c| c.name.get_ref().as_str())
            .collect();
        let mut keyframes = KeyframePool::<MAX_KEYFRAMES>::new();
        let mut plans = Vec::with_capacity(file.clips.len());
        for (ci, clip) in file.clips.iter().enumerate() {
            let cname = clip.name.get_ref().as_str();
            if cname.is_empty() {
                return Err(self.err(clip.name.span(), "clip name is empty"));
            }
            if cname.len() > NAME_CAPACITY {
                return Err(self.err(
                    clip.name.span(),
                    format!("clip name '{cname}' is longer than {NAME_CAPACITY} bytes"),
                ));
            }
            if clip_names[..ci].contains(&cname) {
                return Err(self.err(clip.name.span(), format!("duplicate clip '{cname}'")));
            }
            let kfs = clip.keyframes.get_ref();
            if kfs.is_empty() {
                return Err(self.err(
                    clip.keyframes.span(),
                    format!("clip '{cname}' has no keyframes"),
                ));
            }
            let first = keyframes.count();
            for kf in kfs {
                let pname = kf.pose.get_ref();
                let pose = pose_names.iter().position(|n| n == pname).ok_or_else(|| {
                    self.err(
                        kf.pose.span(),
                        format!("clip '{cname}': unknown key pose '{pname}'"),
                    )
                })?;
                let d = self.duration(&kf.duration, &format!("clip '{cname}'"))?;
                keyframes
                    .push(d, PoseIndex(pose as u16))
                    .map_err(|e| self.err(kf.duration.span(), format!("clip '{cname}': {e}")))?;
            }
            plans.push(ClipPlan {
                name: clip.name.get_ref().clone(),
                span: clip.name.span(),
                first: KeyframeIndex(first as u16),
                last: KeyframeIndex((keyframes.count() - 1) as u16),
                forward: self.terminus(clip.forward.as_ref(), &clip_names)?,
                reverse: self.terminus(clip.reverse.as_ref(), &clip_names)?,
            });
        }
        Ok((keyframes, plans))
    }

    /// The clip pool over the (leaked) keyframes. Every clip goes in first and the terminus
    /// actions after: core's `push` only takes a `play:` target that already exists, and a
    /// file may name a clip defined further down, or two clips may play each other.
    pub(super) fn clip_pool(
        &self,
        keyframes: &'static KeyframePool<MAX_KEYFRAMES>,
        plans: &[ClipPlan],
    ) -> Result<ClipPool<'static, MAX_KEYFRAMES, MAX_CLIPS>, RigError> {
        let mut pool = ClipPool::new(keyframes);
        let fail = |p: &ClipPlan, e| self.err(p.span.clone(), format!("clip '{}': {e}", p.name));
        let mut indices = Vec::with_capacity(plans.len());
        for p in plans {
            let spec = ClipSpec::new(&p.name, p.first, p.last);
            indices.push(pool.push(spec).map_err(|e| fail(p, e))?);
        }
        for (p, index) in plans.iter().zip(indices) {
            pool.set_terminus_actions(index, p.forward, p.reverse)
                .map_err(|e| fail(p, e))?;
        }
        Ok(pool)
    }
}
