//! Metric values in units a person reads at a glance — 22.0 µm, not 2.19613e-5 — for the
//! campaign report. The unit follows from the metric's name (pivot's names end in their SI
//! unit: `_m`, `_n`, `_rad`; scales and counts say so); one prefix is chosen per metric
//! from the largest value shown, so that a table or an axis compares like with like.

/// What a metric measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Length,
    Force,
    Angle,
    /// A task scale in [0, 1], shown as a percentage.
    Share,
    /// Periods, events, cases.
    Count,
    Plain,
}

fn kind(metric: &str) -> Kind {
    if metric.ends_with("_m") {
        Kind::Length
    } else if metric.ends_with("_n") {
        Kind::Force
    } else if metric.ends_with("_rad") {
        Kind::Angle
    } else if metric.contains("min_scale") {
        Kind::Share
    } else if metric.starts_with("violations")
        || metric.starts_with("measured_violations")
        || metric.ends_with("periods")
        || metric.ends_with("events")
        || metric.ends_with("periods_at_bound")
        || metric.ends_with("periods_with_saturation")
    {
        Kind::Count
    } else {
        Kind::Plain
    }
}

/// How a metric's values are shown: multiply by `factor`, then write `label` after.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub factor: f64,
    pub label: &'static str,
}

impl Unit {
    /// `value` in this unit, to three significant digits (counts whole, with thousands
    /// separators).
    pub fn show(&self, value: f64) -> String {
        if !value.is_finite() {
            return "—".into();
        }
        let v = value * self.factor;
        let number = if self.label.is_empty() && v.fract() == 0.0 && v.abs() < 1e15 {
            thousands(v as i64)
        } else {
            three_digits(v)
        };
        match self.label {
            "" => number,
            "%" => format!("{number} %"),
            l => format!("{number} {l}"),
        }
    }
}

/// The unit for `metric` whose values reach `largest` in size.
pub fn unit(metric: &str, largest: f64) -> Unit {
    let big = largest.abs();
    let prefixed = |base: &'static str, milli: &'static str, micro: &'static str| {
        if big >= 1.0 {
            Unit {
                factor: 1.0,
                label: base,
            }
        } else if big >= 1e-3 {
            Unit {
                factor: 1e3,
                label: milli,
            }
        } else {
            Unit {
                factor: 1e6,
                label: micro,
            }
        }
    };
    match kind(metric) {
        Kind::Length => prefixed("m", "mm", "µm"),
        Kind::Force => prefixed("N", "mN", "µN"),
        Kind::Angle => prefixed("rad", "mrad", "µrad"),
        Kind::Share => Unit {
            factor: 100.0,
            label: "%",
        },
        Kind::Count | Kind::Plain => Unit {
            factor: 1.0,
            label: "",
        },
    }
}

/// Three significant digits, without an exponent between 0.001 and 10⁶.
fn three_digits(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

/// A whole number with thousands separators (19,200).
pub fn thousands(n: i64) -> String {
    let digits = n.unsigned_abs().to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    if n < 0 {
        format!("-{out}")
    } else {
        out
    }
}

/// The scene's failed assertions of a run that ran to its end, in their units:
/// `rcm.model_max_m reached 15.2 µm (bound ≤ 10.0 µm) at t = 7.529 s`.
pub fn failed_assertions(summary: &crate::Summary) -> Option<String> {
    let failed: Vec<String> = summary
        .assertions
        .iter()
        .filter(|a| !a.passed && !a.skipped)
        .map(|a| {
            // "<= 2e-5 and >= 1e-6": each side's relation and number.
            let sides: Vec<(&str, f64)> = a
                .bound
                .split(" and ")
                .filter_map(|b| {
                    let (rel, x) = b.split_once(' ')?;
                    Some((if rel == "<=" { "≤" } else { "≥" }, x.trim().parse().ok()?))
                })
                .collect();
            let largest = sides.iter().fold(a.value.abs(), |m, (_, b)| m.max(b.abs()));
            let u = unit(&a.name, largest);
            let bound: Vec<String> = sides
                .iter()
                .map(|(r, b)| format!("{r} {}", u.show(*b)))
                .collect();
            let at = a
                .at_s
                .map_or(String::new(), |t| format!(" at t = {t:.3} s"));
            format!(
                "{} reached {} (bound {}){at}",
                a.name,
                u.show(a.value),
                bound.join(" and ")
            )
        })
        .collect();
    (!failed.is_empty()).then(|| format!("assertion failed: {}", failed.join("; ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `value` of `metric` in its own best unit.
    fn human(metric: &str, value: f64) -> String {
        unit(metric, value).show(value)
    }

    #[test]
    fn values_read_in_their_units() {
        assert_eq!(human("rcm.measured_max_m", 2.19613e-5), "22.0 µm");
        assert_eq!(human("tip.max_off_path_m", 0.00364), "3.64 mm");
        assert_eq!(human("insertion.max_m", 1.25), "1.25 m");
        assert_eq!(human("trocar.max_force_n", 0.0213), "21.3 mN");
        assert_eq!(human("tip.deviation_max_rad", 0.5), "500 mrad");
        assert_eq!(human("scaling.min_scale.tip", 0.84983), "85.0 %");
        assert_eq!(human("violations.position", 0.0), "0");
        assert_eq!(human("scaling.scaled_periods.tip", 1218.0), "1,218");
        assert_eq!(human("rcm.lost_events", 1_234_567.0), "1,234,567");
        assert_eq!(human("tip.deviation_rms_rad", 3.3e-15), "3.30e-9 µrad");
        assert_eq!(human("rcm.model_max_m", f64::NAN), "—");
    }

    #[test]
    fn a_failed_assertion_reads_in_its_unit() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes/paper-velocity.toml");
        let sets = [
            "duration_s=1.2".to_string(),
            r#"assert=[{metric = "rcm.model_max_m", max = 1e-9}]"#.to_string(),
        ];
        let scene = crate::Scene::load(&file, &sets).unwrap();
        let s = crate::run(&scene, crate::RunOptions::default())
            .unwrap()
            .summary;
        let why = failed_assertions(&s).unwrap();
        let value = human("rcm.model_max_m", s.rcm.model_max_m);
        assert!(
            why.starts_with("assertion failed: rcm.model_max_m reached "),
            "{why}"
        );
        assert!(
            why.contains(&value) && why.contains("µm (bound ≤ 0.00100 µm) at t = "),
            "{why}"
        );
    }

    #[test]
    fn a_metric_keeps_one_unit_across_its_values() {
        let u = unit("rcm.measured_max_m", 1.3e-4);
        assert_eq!(
            (u.show(1.3e-4), u.show(2.0e-6)),
            ("130 µm".into(), "2.00 µm".into())
        );
        let u = unit("rcm.measured_max_m", 2.5e-3);
        assert_eq!(u.show(2.0e-6), "0.00200 mm");
    }
}
