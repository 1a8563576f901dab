//! [`model_method!`]: the one pattern of the compiled model's array methods, written once.
//!
//! Every such method takes joint-value arrays (`(n,)` for one state, `(N, n)` for a batch, all with
//! the same number of rows), perhaps a tool wrench and keyword options, and `out=`; it reads the
//! arrays ([`crate::arrays::joint_values_held`], [`crate::arrays::rows_of`],
//! [`crate::arrays::wrench`]) and hands the core's one-state and batch calls to
//! [`crate::arrays::run`]. An invocation gives only what differs:
//!
//! ```text
//! model_method! {
//!     /// docstring (the user documentation; see crate::dynamics)
//!     #[pyo3(signature = (q, qd, f_tool = None, *, flag = true, out = None))]
//!     fn name(q, qd) wrench f_tool options(flag: bool) -> |n| Per::vector(n);
//!     before { let x = check(flag)?; }              // optional: runs before the arrays are read
//!                                                   // (`model m` after the options names the
//!                                                   // core model for `before` and the shape)
//!     one |m, d, o| core_call(m, d, q, qd, f_tool, o);    // one state, this thread's workspace
//!     many |m, o| core_batch(m, q, qd, f_tool, o)        // a batch, without the GIL
//! }
//! ```
//!
//! Inside `one` and `many` each joint argument (`q`, `qd`, ...) is its flat `&[f64]` and the wrench
//! an `Option<&[f64]>`. `many none` makes a method for one state only (a batch is a `ShapeError`).

/// See the module documentation.
macro_rules! model_method {
    (
        $(#[$($attr:tt)*])*
        fn $name:ident($($x:ident),+) $(wrench $w:ident)? $(options($($kw:ident: $kwty:ty),+))?
            $(model $mm:ident)? -> |$pn:ident| $per:expr;
        $(before { $($pre:stmt;)* })?
        one |$m:ident, $d:ident, $o:ident| $one:expr;
        many $($many:tt)+
    ) => {
        #[pyo3::pymethods]
        impl $crate::PyModel {
            $(#[$($attr)*])*
            #[allow(clippy::too_many_arguments)]
            fn $name<'py>(
                &self,
                py: pyo3::Python<'py>,
                $($x: &pyo3::Bound<'py, pyo3::PyAny>,)+
                $($w: Option<&pyo3::Bound<'py, pyo3::PyAny>>,)?
                $($($kw: $kwty,)+)?
                out: Option<&pyo3::Bound<'py, pyo3::PyAny>>,
            ) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::PyAny>> {
                $(let $mm = &self.model;)?
                $($($pre;)*)?
                let n = self.model.n();
                $(let $x = $crate::arrays::joint_values_held(py, $x, n, stringify!($x))?;)+
                let rows = $crate::arrays::rows_of(&[$((stringify!($x), &$x)),+])?;
                $crate::method::model_method!(@one_state $name, rows, n, $($many)+);
                $(
                    let held = $crate::arrays::wrench(py, $w, rows)?;
                    let $w = held.as_ref().map(|a| a.as_slice()).transpose()?;
                )?
                $(let $x = $x.slice();)+
                let per = {
                    let $pn = n;
                    $per
                };
                $crate::arrays::run(
                    py,
                    self,
                    rows,
                    per,
                    out,
                    &[$($x),+],
                    |$m, $d, $o| $one,
                    $crate::method::model_method!(@many $($many)+),
                )
            }
        }
    };
    // `many none`: one state only.
    (@one_state $name:ident, $rows:ident, $n:ident, none) => {
        if $rows.is_some() {
            return Err($crate::errors::ShapeError::new_err(format!("{}: expected one state of shape ({},)", stringify!($name), $n),
            ));
        }
    };
    (@one_state $name:ident, $rows:ident, $n:ident, $($many:tt)+) => {};
    (@many none) => {
        |_: &armlab_core::Model, _: &mut [f64]| Ok(())
    };
    (@many |$bm:ident, $bo:ident| $many:expr) => {
        |$bm: &armlab_core::Model, $bo: &mut [f64]| $many
    };
}
pub(crate) use model_method;
