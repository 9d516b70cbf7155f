//! `report.html`: one self-contained page of a suite for people — no network, images by
//! relative path into the run folders next to it. The suite table (sortable by any column,
//! failures first), then a section per run: its checks, the flight plot (mode changes,
//! companion decisions and the time limit marked), the top-down view (track, chosen point,
//! touchdown, its clearance circle and the camera's footprint in each decision frame) and
//! each decision frame as a colour preview with the detector mask (obstacles red, unknown
//! dimmed) and the chosen landing disc (green) drawn in, linked to its raw depth and mask.

use crate::suite::summary::Summary;
use crate::suite::Entry;
use std::fmt::Write as _;
use std::path::Path;

/// Escapes text for HTML.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A path relative to the report as a URL path (each segment percent-encoded as needed).
fn href(path: &Path) -> String {
    let mut out = String::new();
    for (i, part) in path.components().enumerate() {
        if i > 0 {
            out.push('/');
        }
        for b in part.as_os_str().to_string_lossy().bytes() {
            if b.is_ascii_alphanumeric() || b"-_.~=,".contains(&b) {
                out.push(b as char);
            } else {
                let _ = write!(out, "%{b:02X}");
            }
        }
    }
    out
}

/// The decision frames of a run folder: `(preview, stem)` file names, in frame order.
fn decision_frames(dir: &Path) -> Vec<(String, String)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut frames: Vec<(String, String)> = entries
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter_map(|n| {
            let stem = n.strip_suffix("_preview.png")?.to_string();
            Some((n, stem))
        })
        .collect();
    frames.sort();
    frames
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or(String::new(), |x| format!("{x:.digits$}"))
}

fn anchor(e: &Entry) -> String {
    format!("run-{}", href(&e.artifacts))
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em;color:#222}\
table{border-collapse:collapse;font-size:13px}th,td{border:1px solid #ccc;padding:3px 6px;text-align:left}\
th{background:#eee;cursor:pointer;user-select:none}tr.fail td{background:#fde8e8}tr.pass td:first-child{color:#1a7f37}\
tr.fail td:first-child{color:#c62828;font-weight:bold}section{border-top:2px solid #ddd;margin-top:2em;padding-top:.5em}\
img{max-width:100%;border:1px solid #ddd}.plots{display:flex;flex-wrap:wrap;gap:12px}.plots img{max-width:48%}\
.frames{display:flex;flex-wrap:wrap;gap:10px}.frame{font-size:12px}.frame img{width:320px}\
ul.checks{font-size:13px}.bad{color:#c62828}";

const SCRIPT: &str = "window.onerror=function(m){document.body.setAttribute('data-error',String(m));};\
function sortBy(th){var t=th.closest('table'),i=Array.prototype.indexOf.call(th.parentNode.children,th),\
b=t.tBodies[0],rows=Array.prototype.slice.call(b.rows),asc=th.getAttribute('data-asc')!=='1';\
th.setAttribute('data-asc',asc?'1':'0');rows.sort(function(x,y){var a=x.cells[i].getAttribute('data-v')||x.cells[i].textContent,\
c=y.cells[i].getAttribute('data-v')||y.cells[i].textContent,na=parseFloat(a),nc=parseFloat(c);\
var r=(!isNaN(na)&&!isNaN(nc))?na-nc:a.localeCompare(c);return asc?r:-r;});rows.forEach(function(r){b.appendChild(r);});}\
document.addEventListener('DOMContentLoaded',function(){var h=document.querySelectorAll('#runs th');\
for(var k=0;k<h.length;k++){h[k].addEventListener('click',function(){sortBy(this);});}\
document.body.setAttribute('data-ready','1');});";

/// The report of `summary`, whose run folders lie under `out` (the report's own folder).
pub fn suite_html(summary: &Summary, out: &Path) -> String {
    let mut h = String::with_capacity(64 * 1024);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>landsim suite: {} passed, {} failed</title>\
<style>{STYLE}</style><script>{SCRIPT}</script></head><body>\n<h1>landsim suite</h1>\n<p><b>{} passed, {} failed</b> of {} runs ({} scenario files × {} seeds{}). Click a column to sort.</p>\n",
        summary.passed,
        summary.failed,
        summary.passed,
        summary.failed,
        summary.runs.len(),
        summary.scenarios.len(),
        summary.seeds,
        summary
            .shard
            .map_or(String::new(), |s| format!(", shard {}/{}", s.index, s.count))
    );
    h.push_str("<table id=\"runs\"><thead><tr><th>result</th><th>scenario</th><th>file</th><th>seed</th><th>outcome</th>\
<th>touchdown x</th><th>touchdown y</th><th>clearance m</th><th>v_z m/s</th><th>land s</th><th>decisions</th><th>failure</th></tr></thead><tbody>\n");
    let mut order: Vec<&Entry> = summary.runs.iter().collect();
    order.sort_by_key(|e| e.passed);
    for e in &order {
        let (class, mark) = if e.passed {
            ("pass", "PASS")
        } else if e.is_error() {
            ("fail", "ERROR")
        } else {
            ("fail", "FAIL")
        };
        let _ = writeln!(
            h,
            "<tr class=\"{class}\"><td data-v=\"{}\">{mark}</td><td><a href=\"#{}\">{}</a></td><td>{}</td><td>{}</td><td>{}</td>\
<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            u8::from(e.passed),
            anchor(e),
            escape(&e.scenario),
            escape(&e.file),
            e.seed.map_or(String::new(), |s| s.to_string()),
            escape(&e.outcome),
            opt(e.touchdown_m.map(|p| p[0]), 2),
            opt(e.touchdown_m.map(|p| p[1]), 2),
            opt(e.clearance_m, 2),
            opt(e.vertical_speed_mps, 2),
            opt(e.time_to_land_s, 1),
            e.decisions.map_or(String::new(), |d| d.to_string()),
            escape(e.failure.as_deref().unwrap_or(""))
        );
    }
    h.push_str("</tbody></table>\n");
    for e in &order {
        let dir = out.join(&e.artifacts);
        let rel = |name: &str| href(&e.artifacts.join(name));
        let _ = write!(
            h,
            "<section id=\"{}\"><h2>{} — seed {} — {}</h2>\n<p>file <code>{}</code>, outcome <b>{}</b>, {:.1} s simulated; <a href=\"{}\">result.json</a>, <a href=\"{}\">trajectory.csv</a></p>\n",
            anchor(e),
            escape(&e.scenario),
            e.seed.map_or("-".to_string(), |s| s.to_string()),
            if e.passed { "PASS" } else { "FAIL" },
            escape(&e.file),
            escape(&e.outcome),
            e.sim_time_s,
            rel("result.json"),
            rel("trajectory.csv")
        );
        if let Some(f) = &e.failure {
            let _ = writeln!(h, "<p class=\"bad\">{}</p>", escape(f));
        }
        if !e.checks.is_empty() {
            h.push_str("<ul class=\"checks\">");
            for c in &e.checks {
                let _ = write!(
                    h,
                    "<li class=\"{}\">{} {}</li>",
                    if c.passed { "" } else { "bad" },
                    if c.passed { "✔" } else { "✘" },
                    escape(&crate::suite::describe_check(c))
                );
            }
            h.push_str("</ul>\n");
        }
        if dir.join("flight.png").is_file() {
            let _ = writeln!(
                h,
                "<div class=\"plots\"><img loading=\"lazy\" alt=\"flight plot\" src=\"{}\"><img loading=\"lazy\" alt=\"top-down view\" src=\"{}\"></div>",
                rel("flight.png"),
                rel("topdown.png")
            );
        }
        let frames = decision_frames(&dir);
        if !frames.is_empty() {
            h.push_str("<h3>decision frames</h3><div class=\"frames\">");
            for (preview, stem) in frames {
                let _ = write!(
                    h,
                    "<div class=\"frame\"><div>{} (<a href=\"{}\">depth</a>, <a href=\"{}\">mask</a>)</div><img loading=\"lazy\" alt=\"depth preview with the detector mask and the landing disc\" src=\"{}\"></div>",
                    escape(&stem),
                    rel(&format!("{stem}_depth.png")),
                    rel(&format!("{stem}_mask.png")),
                    rel(&preview)
                );
            }
            h.push_str("</div>\n");
        }
        h.push_str("</section>\n");
    }
    h.push_str("</body></html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::suite::junit::tests::entry;

    #[test]
    fn the_report_lists_failures_first_and_escapes_text() {
        let mut bad = entry(false, "crashed");
        bad.scenario = "<script>x</script>".into();
        let s = Summary::new(
            vec!["desk_edge".into()],
            1,
            None,
            vec![entry(true, "landed"), bad],
        );
        let html = suite_html(&s, Path::new("/nonexistent"));
        assert!(!html.contains("<script>x"), "escaped");
        let fail = html.find("<tr class=\"fail\"").unwrap();
        let pass = html.find("<tr class=\"pass\"").unwrap();
        assert!(fail < pass);
        assert!(
            !html.contains("http://") && !html.contains("https://"),
            "no network"
        );
    }

    #[test]
    fn hrefs_are_relative_and_encoded() {
        assert_eq!(
            href(Path::new("a b-seed1/flight.png")),
            "a%20b-seed1/flight.png"
        );
    }
}
