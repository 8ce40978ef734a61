//! `wec inspect FILE.mcap`: what a recording holds — channels, schemas, message counts,
//! time range, metadata. A file that is not MCAP is bad input (exit 2); so is a file cut
//! short, after listing what it holds up to its last complete chunk.

use std::io::Write;
use std::path::Path;

use crate::error::{CliError, CliResult};
use crate::record::{self, Inspection, RecordingEnd};

fn seconds(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// The text `wec inspect` prints.
pub fn report(i: &Inspection) -> String {
    let mut s = String::new();
    let state = match &i.end {
        RecordingEnd::Finished => "complete file".to_string(),
        RecordingEnd::Truncated { .. } => "CUT SHORT".to_string(),
    };
    s.push_str(&format!(
        "{}: {} bytes, {state}; {} chunks ({}); written by {}\n",
        i.path.display(),
        i.bytes,
        i.chunks,
        if i.compression.is_empty() {
            "none".to_string()
        } else {
            i.compression
                .iter()
                .map(|c| {
                    if c.is_empty() {
                        "uncompressed"
                    } else {
                        c.as_str()
                    }
                })
                .collect::<Vec<_>>()
                .join(", ")
        },
        if i.library.is_empty() {
            "an unnamed library"
        } else {
            &i.library
        },
    ));
    let width = i.topics.iter().map(|t| t.topic.len()).max().unwrap_or(5);
    let schema_width = i
        .topics
        .iter()
        .map(|t| t.schema_name.len())
        .max()
        .unwrap_or(6);
    s.push_str(&format!("channels ({}):\n", i.topics.len()));
    for t in &i.topics {
        let span = match (t.first_ns, t.last_ns) {
            (Some(a), Some(b)) => {
                let rate = if t.messages > 1 && b > a {
                    format!(", {:.2} Hz", (t.messages - 1) as f64 / seconds(b - a))
                } else {
                    String::new()
                };
                format!("{:.3} – {:.3} s{rate}", seconds(a), seconds(b))
            }
            _ => "no messages".into(),
        };
        s.push_str(&format!(
            "  {:<width$}  {:<schema_width$}  ({} schema, {} messages)  {:>7} messages  {span}\n",
            t.topic,
            if t.schema_name.is_empty() {
                "(no schema)"
            } else {
                &t.schema_name
            },
            if t.schema_encoding.is_empty() {
                "no"
            } else {
                &t.schema_encoding
            },
            t.message_encoding,
            t.messages,
        ));
    }
    match i.time_range_ns() {
        Some((a, b)) => s.push_str(&format!(
            "time range: {:.3} – {:.3} s ({:.3} s), {} messages\n",
            seconds(a),
            seconds(b),
            seconds(b - a),
            i.topics.iter().map(|t| t.messages).sum::<u64>()
        )),
        None => s.push_str("time range: no messages\n"),
    }
    s.push_str(&format!(
        "metadata ({}): {}\n",
        i.metadata.len(),
        i.metadata
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    for (name, map) in &i.metadata {
        for (k, v) in map {
            // Long texts (the scenario) are summarised by their size.
            let shown = if v.contains('\n') || v.len() > 100 {
                format!("({} lines, {} bytes)", v.lines().count(), v.len())
            } else {
                v.clone()
            };
            s.push_str(&format!("  {name}.{k}: {shown}\n"));
        }
    }
    s
}

/// Runs `wec inspect`.
pub fn run(path: &Path) -> CliResult<()> {
    let inspection = record::inspect(path).map_err(|e| CliError::BadInput(e.to_string()))?;
    let text = report(&inspection);
    let mut w = std::io::stdout().lock();
    let _ = w.write_all(text.as_bytes());
    let _ = w.flush();
    match &inspection.end {
        RecordingEnd::Finished => Ok(()),
        RecordingEnd::Truncated { reason } => Err(CliError::BadInput(format!(
            "{}: not a complete recording: {reason} (listed above: what it holds up to there)",
            path.display()
        ))),
    }
}
