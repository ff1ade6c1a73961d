//! `report.html`: one self-contained page (inline SVG, no scripts) with the campaign's
//! assertions, a histogram per metric and the worst-case table with rerun commands.

use std::fmt::Write;

use super::aggregate::Aggregate;
use super::CaseRecord;
use crate::scene::readable;

const BINS: usize = 24;

pub fn html(a: &Aggregate, records: &[CaseRecord], figures: &[(u64, String)]) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>{name}</title><style>\
         body{{font-family:sans-serif;margin:2em;max-width:70em}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:.2em .6em;text-align:right}}.fail{{color:#b00}}\
         .ok{{color:#070}}code{{font-size:.85em}}</style></head><body><h1>Campaign {name}</h1>\
         <p>{cases} of {planned} cases of <code>{scene}</code> (seed {seed}): {passed} passed, \
         {failed} failed ({refused} refused at load); {periods} control periods.</p>",
        name = esc(&a.name),
        cases = a.cases,
        planned = a.cases_planned,
        scene = esc(&a.scene),
        seed = a.seed,
        passed = a.passed,
        failed = a.failed,
        refused = a.refused,
        periods = a.periods,
    );
    h.push_str("<h2>Assertions</h2><table><tr><th>metric</th><th>stat</th><th>bound</th><th>value</th><th></th></tr>");
    for r in &a.assertions {
        let bound = match (r.min, r.max) {
            (Some(lo), Some(hi)) => format!("{} … {}", readable(lo), readable(hi)),
            (Some(lo), None) => format!("≥ {}", readable(lo)),
            (None, Some(hi)) => format!("≤ {}", readable(hi)),
            (None, None) => String::new(),
        };
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{bound}</td><td>{}</td><td class=\"{}\">{}</td></tr>",
            esc(&r.metric),
            r.stat,
            r.value.map_or("—".into(), readable),
            if r.passed { "ok" } else { "fail" },
            if r.passed { "passed" } else { "FAILED" },
        );
    }
    h.push_str("</table><h2>Metrics</h2>");
    for (name, stats) in &a.metrics {
        let values: Vec<f64> = records
            .iter()
            .filter_map(|r| r.metrics.get(name).copied().flatten())
            .collect();
        let _ = write!(
            h,
            "<h3>{}</h3><p>{} cases; min {}, median {}, p95 {}, p99 {}, max {}</p>{}",
            esc(name),
            stats.count,
            opt(stats.min),
            opt(stats.median),
            opt(stats.p95),
            opt(stats.p99),
            opt(stats.max),
            histogram(&values)
        );
        if let Some(worst) = a.worst.get(name).filter(|w| !w.is_empty()) {
            h.push_str("<table><tr><th>case</th><th>value</th><th>rerun</th></tr>");
            for w in worst {
                let _ = write!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td><code>{}</code></td></tr>",
                    w.case,
                    readable(w.value),
                    esc(&w.command)
                );
            }
            h.push_str("</table>");
        }
    }
    if !a.failed_cases.is_empty() {
        h.push_str(
            "<h2>Failed cases</h2><table><tr><th>case</th><th>how it ended</th><th>rerun</th></tr>",
        );
        for f in &a.failed_cases {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td><code>{}</code></td></tr>",
                f.case,
                esc(f
                    .message
                    .as_deref()
                    .or(f.stop_kind.as_deref())
                    .unwrap_or("an assertion failed")),
                esc(&f.command)
            );
        }
        h.push_str("</table>");
    }
    if !figures.is_empty() {
        h.push_str("<h2>Kept cases</h2><p>Each metric's worst case and the first failed ones, rerun with their full outputs in <code>cases/case-&lt;i&gt;/</code>: the RCM error and tip deviation over time.</p>");
        for (case, svg) in figures {
            // The figure without its XML prolog, inline.
            let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
            let _ = write!(
                h,
                "<h3>case {case}</h3><div style=\"max-width:60em\">{body}</div>"
            );
        }
    }
    h.push_str("</body></html>\n");
    h
}

fn opt(v: Option<f64>) -> String {
    v.map_or("—".into(), readable)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An SVG bar chart of `values` in [`BINS`] equal bins between their min and max.
fn histogram(values: &[f64]) -> String {
    let (w, ht) = (480.0, 120.0);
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
    let top = *counts.iter().max().unwrap_or(&1) as f64;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{}\">",
        ht + 16.0
    );
    let bar = w / BINS as f64;
    for (k, &c) in counts.iter().enumerate() {
        let bh = ht * c as f64 / top;
        let _ = write!(
            s,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"#4a7ab8\"><title>{c}</title></rect>",
            k as f64 * bar,
            ht - bh,
            bar - 1.0
        );
    }
    let _ = write!(
        s,
        "<text x=\"0\" y=\"{y}\" font-size=\"11\">{}</text><text x=\"{w}\" y=\"{y}\" font-size=\"11\" text-anchor=\"end\">{}</text></svg>",
        readable(lo),
        readable(hi),
        y = ht + 13.0
    );
    s
}
