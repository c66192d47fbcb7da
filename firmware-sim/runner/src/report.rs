//! The firmware's closing report as it prints it over semihosting: `key=value` lines, read
//! into a map by key.

use crate::Error;
use std::collections::BTreeMap;

/// The figures the firmware reports over semihosting before it exits.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FirmwareReport {
    /// Every `key=value` line, as text.
    pub values: BTreeMap<String, String>,
}

impl FirmwareReport {
    /// Reads the `key=value` lines of semihosting output (other lines are ignored).
    pub fn parse(text: &str) -> Result<FirmwareReport, Error> {
        let values: BTreeMap<String, String> = text
            .lines()
            .filter_map(|l| l.trim().split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        if values.is_empty() {
            return Err(Error::Report(format!("no key=value lines in {text:?}")));
        }
        Ok(FirmwareReport { values })
    }

    /// A figure as a number.
    pub fn get(&self, key: &str) -> Result<u64, Error> {
        let v = self
            .values
            .get(key)
            .ok_or_else(|| Error::Report(format!("no {key}")))?;
        v.parse()
            .map_err(|_| Error::Report(format!("{key}={v} is not a number")))
    }

    /// The last Present Position of each servo (`present_positions=2048,-,...`, in the
    /// firmware's servo order), `None` for a servo that never answered.
    pub fn present_positions(&self) -> Result<Vec<Option<i32>>, Error> {
        let v = self
            .values
            .get("present_positions")
            .ok_or_else(|| Error::Report("no present_positions".into()))?;
        v.split(',')
            .map(|p| match p {
                "-" => Ok(None),
                n => n
                    .parse()
                    .map(Some)
                    .map_err(|_| Error::Report(format!("present_positions={v}: {n}?"))),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_parsing() {
        let r = FirmwareReport::parse("armature-firmware: 2 ticks\nticks=2\nframes=x\n").unwrap();
        assert_eq!(r.get("ticks").unwrap(), 2);
        assert!(matches!(r.get("frames"), Err(Error::Report(_))));
        assert!(matches!(r.get("nope"), Err(Error::Report(_))));
        assert!(FirmwareReport::parse("nothing here").is_err());
    }

    #[test]
    fn present_positions_parse() {
        let r = FirmwareReport::parse("present_positions=2048,-,-7\n").unwrap();
        assert_eq!(
            r.present_positions().unwrap(),
            vec![Some(2048), None, Some(-7)]
        );
        let bad = FirmwareReport::parse("present_positions=1,x\n").unwrap();
        assert!(bad.present_positions().is_err());
    }
}
