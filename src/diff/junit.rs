//! The diff as a JUnit XML report, for CI dashboards: one test case per
//! image, failed when over its threshold, missing, new or not captured.

use super::Diff;

/// The JUnit XML of `diff`.
pub fn junit(diff: &Diff) -> String {
    let mut cases = String::new();
    let mut failures = 0;
    let mut case = |name: &str, failure: Option<String>, out: &mut String| {
        *out += &format!(
            "  <testcase classname=\"mirage.diff\" name=\"{}\">\n",
            escape(name)
        );
        if let Some(message) = failure {
            failures += 1;
            *out += &format!("    <failure message=\"{}\"/>\n", escape(&message));
        }
        *out += "  </testcase>\n";
    };
    for r in &diff.rows {
        let failure = match &r.error {
            Some(e) => Some(e.clone()),
            None if r.failed() => Some(format!(
                "FLIP mean {:.5} is over the {} allowed (max delta {}/255)",
                r.flip_mean, r.threshold, r.max_delta
            )),
            None => None,
        };
        case(&r.name, failure, &mut cases);
    }
    for m in &diff.missing {
        case(m, Some("missing from the new run".into()), &mut cases);
    }
    for e in &diff.extra {
        case(
            e,
            Some("not in the base: bless it to keep it".into()),
            &mut cases,
        );
    }
    for (n, e) in &diff.failures {
        case(n, Some(format!("capture failed: {e}")), &mut cases);
    }
    let tests = diff.rows.len() + diff.missing.len() + diff.extra.len() + diff.failures.len();
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"mirage diff\" tests=\"{tests}\" failures=\"{failures}\">\n{cases}</testsuite>\n"
    )
}

/// Escapes text for an XML attribute.
pub fn escape(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '&' => "&amp;".to_string(),
            '<' => "&lt;".to_string(),
            '>' => "&gt;".to_string(),
            '"' => "&quot;".to_string(),
            '\'' => "&apos;".to_string(),
            c if (c as u32) < 0x20 && c != '\n' && c != '\t' => " ".to_string(),
            c => c.to_string(),
        })
        .collect()
}
