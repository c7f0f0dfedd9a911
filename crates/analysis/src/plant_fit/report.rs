//! The fits as a markdown table: targets, the thesis's values, the
//! shipped plant's and each fit's, then the fitted parameters.

use super::{evaluate, Fit, Free};
use wl_model::PlantParams;

/// The fits as one markdown table: each target, the thesis's value, the
/// plant `shipped`, and per fit its value and residual; then the parameters.
pub fn markdown(shipped: &PlantParams, fits: &[(&str, &Fit)]) -> String {
    let Some((_, first)) = fits.first() else {
        return String::new();
    };
    let mut s = String::from("| target | thesis (tolerance) | shipped |");
    let mut rule = String::from("| --- | --- | --- |");
    for (name, _) in fits {
        s.push_str(&format!(" {name} | residual |"));
        rule.push_str(" --- | --- |");
    }
    s.push('\n');
    s.push_str(&rule);
    s.push('\n');
    for (i, o) in first.outcomes.iter().enumerate() {
        s.push_str(&format!(
            "| {} | {} (± {}) | {:.2} |",
            o.target.name,
            fmt_g(o.target.value),
            fmt_g(o.target.tolerance),
            evaluate(shipped, &o.target.quantity)
        ));
        for (_, f) in fits {
            let o = &f.outcomes[i];
            let mark = if o.met() { "" } else { " (missed)" };
            s.push_str(&format!(" {:.2} | {:+.2}{mark} |", o.fitted, o.residual()));
        }
        s.push('\n');
    }
    let mut keys: Vec<Free> = Vec::new();
    for (_, f) in fits {
        for (k, _, _) in &f.parameters {
            if !keys.contains(k) {
                keys.push(*k);
            }
        }
    }
    for k in keys {
        s.push_str(&format!(
            "| `{}` (fitted) | – | {} |",
            k.key(),
            fmt_g(k.get(shipped))
        ));
        for (_, f) in fits {
            match f.parameters.iter().find(|(q, _, _)| *q == k) {
                Some((_, _, v)) => s.push_str(&format!(" **{}** | |", fmt_g(*v))),
                None => s.push_str(&format!(" {} (held) | |", fmt_g(k.get(&f.plant)))),
            }
        }
        s.push('\n');
    }
    let shipped_cost: f64 = first
        .outcomes
        .iter()
        .map(|o| {
            ((evaluate(shipped, &o.target.quantity) - o.target.value) / o.target.tolerance).powi(2)
        })
        .sum();
    s.push_str(&format!(
        "| weighted cost Σ(residual/tolerance)² | – | {shipped_cost:.2} |"
    ));
    for (_, f) in fits {
        s.push_str(&format!(" {:.2} | |", f.cost));
    }
    s.push('\n');
    s
}

/// Three significant figures, no trailing zeros beyond them.
fn fmt_g(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}
