//! The diff as a JUnit XML report, for CI dashboards: one test case per
//! image. An image over its threshold, missing or new is a `<failure>` (the
//! change the test is there to catch); a capture that failed, or a pair
//! that could not be compared, is an `<error>` (the test could not run).

use super::Diff;

/// What became of one test case.
enum Outcome {
    /// The image is as allowed.
    Passed,
    /// A real difference: message and body.
    Failure(String, String),
    /// The comparison could not be made: message and body.
    Error(String, String),
}

/// The JUnit XML of `diff`.
pub fn junit(diff: &Diff) -> String {
    let cases = outcomes(diff);
    let failures = cases
        .iter()
        .filter(|(_, o, _)| matches!(o, Outcome::Failure(..)))
        .count();
    let errors = cases
        .iter()
        .filter(|(_, o, _)| matches!(o, Outcome::Error(..)))
        .count();
    let mut body = String::new();
    for (name, outcome, seconds) in &cases {
        body += &testcase(name, outcome, *seconds);
    }
    let time: f64 = cases.iter().map(|c| c.2).sum();
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"mirage diff\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{time:.3}\">\n{body}</testsuite>\n",
        cases.len()
    )
}

/// One outcome per image, in the order of the summary, with the seconds
/// its comparison took (0 for an image that was not compared).
fn outcomes(diff: &Diff) -> Vec<(&str, Outcome, f64)> {
    let mut cases = Vec::new();
    for r in &diff.rows {
        let paths = format!("base: {}\nnew: {}", r.base.display(), r.new.display());
        let outcome = match &r.error {
            Some(e) => Outcome::Error(format!("cannot be compared: {e}"), paths),
            None if r.failed() => Outcome::Failure(
                format!(
                    "FLIP mean {:.5} is over the {} allowed (max delta {}/255)",
                    r.flip_mean, r.threshold, r.max_delta
                ),
                paths,
            ),
            None => Outcome::Passed,
        };
        cases.push((r.name.as_str(), outcome, r.seconds));
    }
    for m in &diff.missing {
        cases.push((
            m.as_str(),
            Outcome::Failure(
                "missing from the new run".into(),
                "in the base, not in the new run".into(),
            ),
            0.0,
        ));
    }
    for e in &diff.extra {
        cases.push((
            e.as_str(),
            Outcome::Failure(
                "not in the base: bless it to keep it".into(),
                "in the new run, not in the base".into(),
            ),
            0.0,
        ));
    }
    for (n, e) in &diff.failures {
        cases.push((
            n.as_str(),
            Outcome::Error("the capture failed".into(), e.clone()),
            0.0,
        ));
    }
    cases
}

/// The `<testcase>` element of image `name`.
fn testcase(name: &str, outcome: &Outcome, seconds: f64) -> String {
    let open = format!(
        "  <testcase classname=\"mirage.diff\" name=\"{}\" time=\"{seconds:.3}\"",
        escape(name)
    );
    let (tag, message, body) = match outcome {
        Outcome::Passed => return format!("{open}/>\n"),
        Outcome::Failure(m, b) => ("failure", m, b),
        Outcome::Error(m, b) => ("error", m, b),
    };
    format!(
        "{open}>\n    <{tag} message=\"{}\">{}</{tag}>\n  </testcase>\n",
        escape(message),
        escape(body)
    )
}

/// Escapes text for an XML attribute or element.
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
