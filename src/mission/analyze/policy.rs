//! A mission's policies, checked: what a sample the planner cannot reach gets (`skip` or
//! `abort`), and what a sample that fails gets (a retry count in range, then `skip` or
//! `abort`).

use super::{Analyzer, K};
use crate::mission::raw::RawSampleFailure;
use crate::mission::source::Spanned;
use crate::mission::{AfterRetries, OnSampleFailure, OnUnreachable, Syntax};

const ON_UNREACHABLE: &[&str] = &["skip", "abort"];
const AFTER_RETRIES: &[&str] = &["skip", "abort"];

impl Analyzer<'_> {
    /// The `on_unreachable` policy `raw` names (skip when it names none).
    pub(super) fn on_unreachable(
        &mut self,
        raw: Option<&Spanned<String>>,
    ) -> Option<OnUnreachable> {
        let what = match self.syntax {
            Syntax::Yaml => "`on_unreachable` value",
            Syntax::Dsl => "`on unreachable` choice",
        };
        self.choice(raw, what, ON_UNREACHABLE).map(|o| match o {
            Some("abort") => OnUnreachable::Abort,
            _ => OnUnreachable::Skip,
        })
    }

    /// The policy `raw` says, over the default (one retry, then skip).
    pub(super) fn on_sample_failure(
        &mut self,
        raw: Option<&Spanned<RawSampleFailure>>,
    ) -> Option<OnSampleFailure> {
        let mut policy = OnSampleFailure::DEFAULT;
        let Some(raw) = raw else { return Some(policy) };
        let mut ok = true;
        if let Some(retry) = &raw.value.retry {
            let most = OnSampleFailure::MOST_RETRIES;
            match u8::try_from(retry.value).ok().filter(|r| *r <= most) {
                Some(retries) => policy.retries = retries,
                None => {
                    let help = match self.syntax {
                        Syntax::Yaml => {
                            "`on_sample_failure: { retry: 1, then: skip }` (the default)"
                        }
                        Syntax::Dsl => "`on sample failure retry 1 then skip` (the default)",
                    };
                    let value = self.written(retry);
                    let limit = "a sample is retried 0 to 10 times";
                    self.error(
                        retry.span,
                        K::Limit { what: "the retry count", value, limit, help },
                    );
                    ok = false;
                }
            }
        }
        let what = match self.syntax {
            Syntax::Yaml => "`then` value of `on_sample_failure`",
            Syntax::Dsl => "`then` choice of `on sample failure`",
        };
        match self.choice(raw.value.then.as_ref(), what, AFTER_RETRIES) {
            Some(Some("abort")) => policy.then = AfterRetries::Abort,
            Some(_) => policy.then = AfterRetries::Skip,
            None => ok = false,
        }
        ok.then_some(policy)
    }
}
