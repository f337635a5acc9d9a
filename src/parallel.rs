//! Coarse fork–join on scoped threads, for the one-off work of building
//! and preparing a deck: a few tasks of milliseconds or more each (the two
//! halves of a plate's assembly, the two blocks of a mirrored span, its two
//! rail lines), where a thread costs ~20 µs. A panic in a task resumes in
//! the caller, so the job's `catch_unwind` still sees it.

/// `f` of every item, each on its own thread (the first on the caller's),
/// in the order of `items`.
pub fn map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let Some((first, rest)) = items.split_first() else {
        return Vec::new();
    };
    std::thread::scope(|scope| {
        let f = &f;
        let others: Vec<_> = rest
            .iter()
            .map(|item| scope.spawn(move || f(item)))
            .collect();
        let mut out = Vec::with_capacity(items.len());
        out.push(f(first));
        out.extend(
            others
                .into_iter()
                .map(|task| task.join().unwrap_or_else(|p| std::panic::resume_unwind(p))),
        );
        out
    })
}

/// `(a(), b())`, `b` on a thread of its own.
pub fn join<A, B: Send>(a: impl FnOnce() -> A, b: impl FnOnce() -> B + Send) -> (A, B) {
    std::thread::scope(|scope| {
        let b = scope.spawn(b);
        let a = a();
        (a, b.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_order_and_a_panic_reaches_the_caller() {
        let items: Vec<u64> = (0..5).collect();
        assert_eq!(map(&items, |&i| i * i), vec![0, 1, 4, 9, 16]);
        assert!(map(&[] as &[u64], |&i| i).is_empty());
        let caught = std::panic::catch_unwind(|| {
            map(&[1, 2], |&i| if i == 2 { panic!("task {i}") } else { i })
        });
        let message = caught.expect_err("the panic of the second task");
        assert_eq!(
            message.downcast_ref::<String>().map(String::as_str),
            Some("task 2")
        );
        assert_eq!(join(|| 1, || "two"), (1, "two"));
        let caught = std::panic::catch_unwind(|| join(|| 1, || panic!("the second")));
        let message = caught.expect_err("the panic of the second closure");
        assert_eq!(message.downcast_ref::<&str>(), Some(&"the second"));
    }
}
