//! The first paragraph of a clap error, as one line: what `subdiv` prints
//! after `error: ` for a bad command line, and what `subdiv explore`'s
//! endpoints answer for a bad view (it is read as the same command line).

/// Clap's errors span several lines (what is wrong, its details, a usage
/// line, a tip); keep the first paragraph, which says what is wrong.
pub fn clap_message(e: &clap::Error) -> String {
    let mut text = e.render().to_string();
    // Clap quotes a bad value whole ("invalid value '…' for '--mu <MU>'"),
    // and its rendering drops some control characters: replace everything
    // between the quotes with an excerpt of the value itself.
    use clap::error::{ContextKind, ContextValue};
    if let (Some(ContextValue::String(v)), Some(ContextValue::String(arg))) = (
        e.get(ContextKind::InvalidValue),
        e.get(ContextKind::InvalidArg),
    ) {
        let head = "invalid value '";
        let tail = format!("' for '{arg}'");
        if let (Some(a), Some(b)) = (text.find(head), text.rfind(&tail)) {
            if a + head.len() <= b {
                text.replace_range(a + head.len()..b, &subdiv::error::excerpt(v));
            }
        }
    }
    let para: Vec<&str> = text
        .trim_start()
        .lines()
        .map(str::trim)
        .take_while(|l| !l.is_empty())
        .collect();
    let msg = para.join(" ");
    let msg = msg.strip_prefix("error:").unwrap_or(&msg).trim();
    if msg.is_empty() {
        "invalid command line".to_string()
    } else {
        msg.to_string()
    }
}
