//! A mission's sample-failure policy, checked: a retry count in range, then `skip` or
//! `abort`.

use super::{Analyzer, K};
use crate::mission::raw::RawSampleFailure;
use crate::mission::source::Spanned;
use crate::mission::{AfterRetries, OnSampleFailure, Syntax};

const AFTER_RETRIES: &[&str] = &["skip", "abort"];

impl Analyzer<'_> {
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
                    let value = retry.value.to_string();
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
