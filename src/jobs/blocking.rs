//! The one bridge from async to CPU work: the solver runs here and nowhere
//! else, on tokio's blocking pool, inside the job's span, with panics caught.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind};

use tracing::Span;

/// Runs `work` on the blocking pool inside `span`. A panic becomes
/// `Err(message)`; the worker that awaits this lives on.
pub(super) async fn spawn_blocking_in_span<T, F>(span: Span, work: F) -> Result<T, String>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let handle = tokio::task::spawn_blocking(move || {
        let _entered = span.enter();
        catch_unwind(AssertUnwindSafe(work)).map_err(|payload| panic_message(payload.as_ref()))
    });
    match handle.await {
        Ok(result) => result,
        Err(join_error) => Err(format!("the solver task ended abnormally: {join_error}")),
    }
}

/// The text of a panic payload (`panic!("...")` gives a `&str` or a `String`).
fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_value_comes_back() {
        let r = spawn_blocking_in_span(Span::none(), || 6 * 7).await;
        assert_eq!(r, Ok(42));
    }

    #[tokio::test]
    async fn a_panic_becomes_its_message() {
        let r: Result<(), String> =
            spawn_blocking_in_span(Span::none(), || panic!("index 9 out of range")).await;
        assert_eq!(r, Err("index 9 out of range".to_owned()));
        let n = 3;
        let r: Result<(), String> =
            spawn_blocking_in_span(Span::none(), move || panic!("formatted {n}")).await;
        assert_eq!(r, Err("formatted 3".to_owned()));
    }
}
