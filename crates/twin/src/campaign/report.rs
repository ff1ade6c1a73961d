//! `report.html`: one self-contained page (inline SVG, no scripts) for people: the failed
//! cases first with how each ended, then the assertions, then each metric's statistics,
//! histogram (labelled axes) and worst cases, every value in a readable unit (22.0 µm,
//! 85.0 %), each kept case linked to its outputs.

use std::fmt::Write;

use super::aggregate::Aggregate;
use super::kept::KeptCase;
use super::units::{thousands, unit, Unit};
use super::CaseRecord;

const BINS: usize = 24;

pub fn html(a: &Aggregate, records: &[CaseRecord], kept: &[KeptCase]) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>{name}</title><style>\
         body{{font-family:sans-serif;margin:2em;max-width:70em}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:.2em .6em;text-align:right}}.fail{{color:#b00}}\
         .ok{{color:#070}}code{{font-size:.85em}}td.why{{text-align:left}}</style></head><body>\
         <h1>Campaign {name}</h1>\
         <p>{cases} of {planned} cases of <code>{scene}</code> (seed {seed}): {passed} passed, \
         <span class=\"{cls}\">{failed} failed</span> ({refused} refused at load); {periods} \
         control periods.</p>",
        name = esc(&a.name),
        cases = a.cases,
        planned = a.cases_planned,
        scene = esc(&a.scene),
        seed = a.seed,
        passed = a.passed,
        failed = a.failed,
        cls = if a.failed > 0 { "fail" } else { "ok" },
        refused = a.refused,
        periods = thousands(a.periods as i64),
    );
    failed_cases(&mut h, a, kept);
    assertions(&mut h, a, records);
    metrics(&mut h, a, records, kept);
    kept_figures(&mut h, kept);
    h.push_str("</body></html>\n");
    h
}

/// The failed cases, first: how each ended, a link to its outputs if kept, its rerun.
fn failed_cases(h: &mut String, a: &Aggregate, kept: &[KeptCase]) {
    if a.failed_cases.is_empty() {
        return;
    }
    let _ = write!(
        h,
        "<h2 id=\"failed\">Failed cases</h2><p>The first {} of {} failed cases, by index.</p>\
         <table><tr><th>case</th><th>how it ended</th><th>rerun</th></tr>",
        a.failed_cases.len(),
        a.failed
    );
    for f in &a.failed_cases {
        let why = match (f.stop_kind.as_deref(), f.message.as_deref()) {
            (Some(kind), Some(m)) => format!("{kind}: {m}"),
            (Some(kind), None) => kind.to_string(),
            (None, Some(m)) => m.to_string(),
            (None, None) => "ran to its end; a scene assertion failed".into(),
        };
        let _ = write!(
            h,
            "<tr><td>{}</td><td class=\"why\">{}</td><td><code>{}</code></td></tr>",
            case_cell(f.case, kept),
            esc(&why),
            esc(&f.command)
        );
    }
    h.push_str("</table>");
}

/// The campaign's assertions, each bound and value in the metric's unit.
fn assertions(h: &mut String, a: &Aggregate, records: &[CaseRecord]) {
    h.push_str("<h2>Assertions</h2><table><tr><th>metric</th><th>stat</th><th>bound</th><th>value</th><th></th></tr>");
    for r in &a.assertions {
        let largest = [r.min, r.max, r.value, metric_largest(records, &r.metric)]
            .into_iter()
            .flatten()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        let u = unit(&r.metric, largest);
        let bound = match (r.min, r.max) {
            (Some(lo), Some(hi)) => format!("{} … {}", u.show(lo), u.show(hi)),
            (Some(lo), None) => format!("≥ {}", u.show(lo)),
            (None, Some(hi)) => format!("≤ {}", u.show(hi)),
            (None, None) => String::new(),
        };
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{bound}</td><td>{}</td><td class=\"{}\">{}</td></tr>",
            esc(&r.metric),
            r.stat,
            r.value.map_or("—".into(), |v| u.show(v)),
            if r.passed { "ok" } else { "fail" },
            if r.passed { "passed" } else { "FAILED" },
        );
    }
    h.push_str("</table>");
}

/// The largest size any case reached on `metric`.
fn metric_largest(records: &[CaseRecord], metric: &str) -> Option<f64> {
    records
        .iter()
        .filter_map(|r| r.metrics.get(metric).copied().flatten())
        .map(f64::abs)
        .reduce(f64::max)
}

/// Per metric: the statistics, the histogram, the worst cases.
fn metrics(h: &mut String, a: &Aggregate, records: &[CaseRecord], kept: &[KeptCase]) {
    h.push_str("<h2>Metrics</h2>");
    for (name, stats) in &a.metrics {
        let values: Vec<f64> = records
            .iter()
            .filter_map(|r| r.metrics.get(name).copied().flatten())
            .collect();
        let u = unit(name, metric_largest(records, name).unwrap_or(0.0));
        let show = |v: Option<f64>| v.map_or("—".into(), |v| u.show(v));
        let _ = write!(
            h,
            "<h3>{}</h3><p>{} cases; min {}, median {}, p95 {}, p99 {}, max {}</p>{}",
            esc(name),
            stats.count,
            show(stats.min),
            show(stats.median),
            show(stats.p95),
            show(stats.p99),
            show(stats.max),
            histogram(name, &values, u)
        );
        if let Some(worst) = a.worst.get(name).filter(|w| !w.is_empty()) {
            h.push_str("<table><tr><th>worst case</th><th>value</th><th>rerun</th></tr>");
            for w in worst {
                let _ = write!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td><code>{}</code></td></tr>",
                    case_cell(w.case, kept),
                    u.show(w.value),
                    esc(&w.command)
                );
            }
            h.push_str("</table>");
        }
    }
}

/// The kept cases' figures, each under a link to its replay page (or its summary).
fn kept_figures(h: &mut String, kept: &[KeptCase]) {
    if kept.is_empty() {
        return;
    }
    h.push_str("<h2>Kept cases</h2><p>Each metric's worst case and the first failed ones, rerun with their full outputs in <code>cases/case-&lt;i&gt;/</code>: the RCM error and tip deviation over time; each title opens the case's replay page.</p>");
    for k in kept {
        // The figure without its XML prolog, inline.
        let svg = k.figure.as_deref().unwrap_or("");
        let body = svg.find("<svg").map_or(svg, |i| &svg[i..]);
        let _ = write!(
            h,
            "<h3 id=\"case-{case}\"><a href=\"{href}\">case {case}</a></h3><div style=\"max-width:60em\">{body}</div>",
            case = k.case,
            href = k.href()
        );
    }
}

/// A case's index, linked to its outputs when it was kept.
fn case_cell(case: u64, kept: &[KeptCase]) -> String {
    match kept.iter().find(|k| k.case == case) {
        Some(k) => format!("<a href=\"{}\">{case}</a>", k.href()),
        None => case.to_string(),
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An SVG bar chart of `values` in [`BINS`] equal bins between their min and max, with
/// its axes labelled: the metric in `u` along x, cases up y.
fn histogram(metric: &str, values: &[f64], u: Unit) -> String {
    let (left, w, ht, bottom) = (44.0, 480.0, 120.0, 34.0);
    if values.is_empty() {
        return String::new();
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut counts = [0usize; BINS];
    for &v in values {
        let k = if hi > lo {
            (((v - lo) / (hi - lo)) * BINS as f64) as usize
        } else {
            0
        };
        counts[k.min(BINS - 1)] += 1;
    }
    let top = *counts.iter().max().unwrap_or(&1);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-size=\"11\">",
        left + w + 8.0,
        ht + bottom
    );
    let bar = w / BINS as f64;
    let width = (hi - lo) / BINS as f64;
    for (k, &c) in counts.iter().enumerate() {
        let bh = ht * c as f64 / top as f64;
        let from = lo + k as f64 * width;
        let _ = write!(
            s,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"#4a7ab8\"><title>{} to {}: {c} cases</title></rect>",
            left + k as f64 * bar,
            ht - bh,
            bar - 1.0,
            u.show(from),
            u.show(from + width),
        );
    }
    let label = match u.label {
        "" => esc(metric),
        l => format!("{} ({l})", esc(metric)),
    };
    let _ = write!(
        s,
        "<line x1=\"{left}\" y1=\"{ht}\" x2=\"{right}\" y2=\"{ht}\" stroke=\"#444\"/>\
         <line x1=\"{left}\" y1=\"0\" x2=\"{left}\" y2=\"{ht}\" stroke=\"#444\"/>\
         <text x=\"{left}\" y=\"{t1}\">{lo}</text>\
         <text x=\"{mid}\" y=\"{t1}\" text-anchor=\"middle\">{midv}</text>\
         <text x=\"{right}\" y=\"{t1}\" text-anchor=\"end\">{hi}</text>\
         <text x=\"{mid}\" y=\"{t2}\" text-anchor=\"middle\" class=\"x-label\">{label}</text>\
         <text x=\"{yl}\" y=\"{ht}\" text-anchor=\"end\">0</text>\
         <text x=\"{yl}\" y=\"10\" text-anchor=\"end\">{top}</text>\
         <text x=\"10\" y=\"{ymid}\" text-anchor=\"middle\" transform=\"rotate(-90 10 {ymid})\" class=\"y-label\">cases</text></svg>",
        right = left + w,
        mid = left + w / 2.0,
        t1 = ht + 13.0,
        t2 = ht + 28.0,
        yl = left - 4.0,
        ymid = ht / 2.0,
        lo = u.show(lo),
        midv = u.show(0.5 * (lo + hi)),
        hi = u.show(hi),
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::CampaignSpec;
    use std::collections::BTreeMap;

    fn record(case: u64, rcm_m: f64, passed: bool) -> CaseRecord {
        let mut metrics = BTreeMap::new();
        metrics.insert("rcm.measured_max_m".to_string(), Some(rcm_m));
        metrics.insert(
            "scaling.min_scale.tip".to_string(),
            Some(0.5 + 0.01 * case as f64),
        );
        CaseRecord {
            case,
            seed: 1,
            overrides: vec![],
            metrics,
            passed,
            completed: passed || case.is_multiple_of(2),
            stop_kind: (!passed && !case.is_multiple_of(2)).then(|| "rcm-lost".to_string()),
            message: (!passed && !case.is_multiple_of(2))
                .then(|| "RCM lost at t = 0.4 s".to_string()),
            periods: 1000,
        }
    }

    /// A person reads the failures first, every value in its unit, and axes that say
    /// what they count.
    #[test]
    fn the_report_reads_for_people() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes/campaigns/paper-velocity-trocar.toml");
        let mut spec = CampaignSpec::load(&file).unwrap();
        spec.metrics = vec!["rcm.measured_max_m".into(), "scaling.min_scale.tip".into()];
        let records: Vec<CaseRecord> = (0..12)
            .map(|k| record(k, 1e-6 * (5.0 + 17.0 * k as f64), k % 5 != 3))
            .collect();
        let a = Aggregate::new(&spec, &records);
        assert!(a.failed > 0);
        let kept = |replay| KeptCase {
            case: 3,
            figure: Some("<svg></svg>".into()),
            replay,
        };
        let page = html(&a, &records, &[kept(false)]);
        let at = |s: &str| {
            page.find(s)
                .unwrap_or_else(|| panic!("no {s:?} in the report"))
        };
        assert!(at("Failed cases") < at("<h2>Metrics"));
        assert!(at("Failed cases") < at("<h2>Assertions"));
        assert!(page.contains("rcm-lost: RCM lost at t = 0.4 s"));
        assert!(page.contains("ran to its end; a scene assertion failed"));
        // 5 µm … 192 µm, as µm; the tip's scales as percentages.
        assert!(
            page.contains("192 µm") && page.contains("5.00 µm"),
            "{page}"
        );
        assert!(page.contains("50.0 %") && page.contains("61.0 %"));
        assert!(!page.contains("1.92e-4") && !page.contains("0.000192"));
        assert!(page.contains("rcm.measured_max_m (µm)</text>"));
        assert!(page.contains("class=\"y-label\">cases</text>"));
        // The kept case links to its outputs wherever it is named: its replay page when
        // it has one.
        assert!(page.contains("<a href=\"cases/case-3/summary.json\">3</a>"));
        let page = html(&a, &records, &[kept(true)]);
        assert!(page.contains("<a href=\"cases/case-3/replay.html\">3</a>"));
        assert!(!page.contains("case-3/summary.json"));
    }
}
