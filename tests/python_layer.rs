//! The Python tests of the envs, run against the pyo3 layer compiled into this test binary: an embedded
//! interpreter imports `quadcone_gym` with this build's `_core` module in place of the installed
//! extension, so that a change to `src/python/` (a cargo-mutants mutant, say) is what the tests exercise.
//!
//! Only with the `python` feature, and only when `QUADCONE_SITE_PACKAGES` names the site-packages of a
//! virtual environment with the `test` extra (the embedded interpreter is the base Python; it needs that
//! folder for numpy, gymnasium and pytest). `docs/robustness.md` ("Mutation testing") gives the command:
//!
//! ```bash
//! QUADCONE_SITE_PACKAGES=$PWD/.venv/lib/python3.11/site-packages \
//!     LD_LIBRARY_PATH=$(python3 -c 'import sysconfig; print(sysconfig.get_config_var("LIBDIR"))') \
//!     cargo test --profile mutants --features python --test python_layer
//! ```
#![cfg(feature = "python")]

use pyo3::prelude::*;
use pyo3::types::PyList;

/// The test files (and the deselection of tests that start another Python process, whose interpreter
/// would be this binary); `-m ""` keeps the tests marked slow, which pyproject.toml's addopts leaves out.
const TESTS: &[&str] = &[
    "tests/test_sim.py",
    "tests/test_env.py",
    "tests/test_v1.py",
    "tests/test_robustness.py",
    "tests/test_refusals.py",
    "tests/test_v0_frozen.py",
    "-k",
    "not human_rendering and not memory_error",
    "-m",
    "",
];

#[test]
fn the_python_env_tests_pass_against_this_build() {
    let Ok(site) = std::env::var("QUADCONE_SITE_PACKAGES") else {
        eprintln!("QUADCONE_SITE_PACKAGES is not set: the Python layer's tests are not run");
        return;
    };
    let root = env!("CARGO_MANIFEST_DIR");
    Python::initialize();
    let code = Python::attach(|py| -> PyResult<i64> {
        let sys = py.import("sys")?;
        let path = sys.getattr("path")?.cast_into::<PyList>()?;
        path.insert(0, site.as_str())?;
        path.insert(0, root)?;
        sys.setattr("argv", vec!["pytest"])?;
        let core = pyo3::wrap_pymodule!(quadcone_gym::python::_core)(py);
        sys.getattr("modules")?.set_item("quadcone_gym._core", core)?;
        py.import("os")?.call_method1("chdir", (root,))?;
        let mut args: Vec<&str> = vec!["-q", "-x", "-p", "no:cacheprovider"];
        args.extend(TESTS);
        py.import("pytest")?.call_method1("main", (args,))?.extract()
    })
    .expect("pytest runs");
    assert_eq!(code, 0, "the Python tests failed against this build of src/python/");
}
