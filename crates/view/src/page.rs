//! The page itself: one HTML file with its style, its scripts (ours, in `page/`) and its
//! data inline, so that it opens from disk with no network.

use serde_json::Value;

const TEMPLATE: &str = include_str!("page/replay.html");
const STYLE: &str = include_str!("page/style.css");
const SCRIPTS: [&str; 5] = [
    include_str!("page/data.js"),
    include_str!("page/gl.js"),
    include_str!("page/plots.js"),
    include_str!("page/timeline.js"),
    include_str!("page/app.js"),
];

/// The HTML page for `data` (a replay's or a live view's).
pub fn page(data: &Value) -> String {
    // Inside <script>, "</" could end the element: JSON may write it as "<\/".
    let json = data.to_string().replace("</", "<\\/");
    let title = data["scene"]["name"].as_str().unwrap_or("run");
    TEMPLATE
        .replace("{{title}}", &escape(title))
        .replace("{{style}}", STYLE)
        .replace("{{script}}", &SCRIPTS.join("\n"))
        .replace("{{data}}", &json)
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
