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
use toml::Spanned;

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

    pub(super) fn clips(
        &self,
        file: &RigFile,
        pose_names: &[String],
    ) -> Result<ClipPool<'static, MAX_KEYFRAMES, MAX_CLIPS>, RigError> {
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
        let mut ranges = Vec::new();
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
                let d = self.finite(&kf.duration, &format!("clip '{cname}': duration"))?;
                if d <= 0.0 {
                    return Err(self.err(
                        kf.duration.span(),
                        format!("clip '{cname}': keyframe duration must be above 0 s, not {d}"),
                    ));
                }
                let d32 = self.to_f32(d, kf.duration.span(), "duration")?;
                keyframes
                    .push(d32, PoseIndex(pose as u16))
                    .map_err(|e| self.err(kf.duration.span(), format!("clip '{cname}': {e}")))?;
            }
            let last = keyframes.count() - 1;
            ranges.push((first, last));
        }
        let keyframes: &'static KeyframePool<MAX_KEYFRAMES> = Box::leak(Box::new(keyframes));
        let mut pool = ClipPool::new(keyframes);
        for (clip, (first, last)) in file.clips.iter().zip(ranges) {
            let fwd = self.terminus(clip.forward.as_ref(), &clip_names)?;
            let rev = self.terminus(clip.reverse.as_ref(), &clip_names)?;
            let spec = ClipSpec::new(
                clip.name.get_ref(),
                KeyframeIndex(first as u16),
                KeyframeIndex(last as u16),
            )
            .with_terminus(fwd, rev);
            pool.push(spec).map_err(|e| {
                self.err(
                    clip.name.span(),
                    format!("clip '{}': {e}", clip.name.get_ref()),
                )
            })?;
        }
        Ok(pool)
    }
}
