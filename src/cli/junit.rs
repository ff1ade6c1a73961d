//! `--junit FILE`: a check's or a campaign's verdicts as JUnit XML, the report GitLab,
//! GitHub and Jenkins show: one test case per scene run (or per campaign assertion), a
//! failure carrying each broken assertion with its value, bound and time.

use std::fmt::Write as _;
use std::path::Path;

use super::CliError;

/// One test case and, when it did not pass, why.
pub struct Case {
    pub name: String,
    /// Wall time (s).
    pub time_s: f64,
    /// A failed assertion each: "metric = value, bound B at t = T s".
    pub failures: Vec<String>,
    /// The run could not be judged (stopped by a signal, a non-finite value).
    pub error: Option<String>,
}

/// Characters XML does not allow in text and attributes, escaped.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && !matches!(c, '\n' | '\t' | '\r') => {}
            c => out.push(c),
        }
    }
    out
}

/// The suite as a JUnit XML document.
pub fn document(suite: &str, cases: &[Case]) -> String {
    let failures = cases.iter().filter(|c| !c.failures.is_empty()).count();
    let errors = cases.iter().filter(|c| c.error.is_some()).count();
    let time: f64 = cases.iter().map(|c| c.time_s).sum();
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<testsuites name=\"pivot\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{time:.3}\">",
        cases.len()
    );
    let _ = writeln!(
        x,
        "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{time:.3}\">",
        escape(suite),
        cases.len()
    );
    for c in cases {
        let _ = write!(
            x,
            "    <testcase classname=\"{}\" name=\"{}\" time=\"{:.3}\"",
            escape(suite),
            escape(&c.name),
            c.time_s
        );
        if c.failures.is_empty() && c.error.is_none() {
            x.push_str("/>\n");
            continue;
        }
        x.push_str(">\n");
        if let Some(first) = c.failures.first() {
            let _ = writeln!(
                x,
                "      <failure type=\"assertion\" message=\"{}\">{}</failure>",
                escape(first),
                escape(&c.failures.join("\n"))
            );
        }
        if let Some(e) = &c.error {
            let _ = writeln!(x, "      <error type=\"run\" message=\"{}\"/>", escape(e));
        }
        x.push_str("    </testcase>\n");
    }
    x.push_str("  </testsuite>\n</testsuites>\n");
    x
}

pub fn write(path: &Path, suite: &str, cases: &[Case]) -> Result<(), CliError> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| CliError::Run(format!("{}: {e}", parent.display())))?;
    }
    std::fs::write(path, document(suite, cases))
        .map_err(|e| CliError::Run(format!("{}: {e}", path.display())))
}
