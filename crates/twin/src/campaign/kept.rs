//! A kept case: a campaign's case rerun with its full outputs, and where the report
//! links it.

/// A case rerun with its full outputs, as the report links it.
#[derive(Clone, Debug, PartialEq)]
pub struct KeptCase {
    pub case: u64,
    /// Its RCM figure (SVG text), when the run drew one.
    pub figure: Option<String>,
    /// Its directory has a replay.html (written by whoever can draw the robot).
    pub replay: bool,
}

impl KeptCase {
    /// Where the report links the case: its replay page, else its summary.
    pub fn href(&self) -> String {
        let file = if self.replay {
            "replay.html"
        } else {
            "summary.json"
        };
        format!("{}/{file}", case_dir_name(self.case))
    }
}

/// `cases/case-<i>`, relative to the campaign's directory.
pub fn case_dir_name(case: u64) -> String {
    format!("cases/case-{case}")
}
