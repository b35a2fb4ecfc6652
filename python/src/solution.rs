//! `mirage.Solution`: a finished solve, the same report `mirage solve --json` prints.

use super::*;

/// One pair's outcome in a [`Solution`].
#[pyclass(module = "mirage", get_all)]
#[derive(Clone)]
pub(crate) struct PairResult {
    pub(crate) index: usize,
    pub(crate) name: Option<String>,
    pub(crate) anchor: bool,
    pub(crate) residual_m: f64,
    pub(crate) residual_px: f64,
    pub(crate) met: bool,
}

/// A finished solve: the same report `mirage solve --json` prints.
#[pyclass(module = "mirage")]
pub(crate) struct Solution {
    pub(crate) report: SolutionReport,
}

#[pymethods]
impl Solution {
    /// Effective parameter values by name.
    /// The frame of a shot this solution is (`Scene.solve_frames`), else `None`.
    #[getter]
    fn frame(&self) -> Option<i64> {
        self.report.frame
    }

    #[getter]
    fn params(&self) -> BTreeMap<String, f64> {
        self.report.params.clone()
    }
    #[getter]
    fn converged(&self) -> bool {
        self.report.converged
    }
    #[getter]
    fn max_residual_m(&self) -> f64 {
        self.report.max_residual_m
    }
    #[getter]
    fn pairs(&self) -> Vec<PairResult> {
        self.report
            .diagnosis
            .pairs
            .iter()
            .map(|p| PairResult {
                index: p.index,
                name: p.name.clone(),
                anchor: p.anchor,
                residual_m: p.residual_m,
                residual_px: p.residual_px,
                met: p.met,
            })
            .collect()
    }
    #[getter]
    fn unreachable(&self) -> Vec<usize> {
        self.report.diagnosis.unreachable.clone()
    }
    #[getter]
    fn conflicts(&self) -> Vec<[usize; 2]> {
        self.report.diagnosis.conflicts.clone()
    }
    #[getter]
    fn unresolved(&self) -> Vec<usize> {
        self.report.diagnosis.unresolved.clone()
    }
    #[getter]
    fn messages(&self) -> Vec<String> {
        self.report.diagnosis.messages.clone()
    }
    #[getter]
    fn solve_ms(&self) -> f64 {
        self.report.solve_ms
    }
    /// Why the search stopped: `"converged"`, `"stalled"`, `"time_limit"`, …
    #[getter]
    fn termination(&self) -> PyResult<String> {
        let v = serde_json::to_value(self.report.termination)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(v.as_str().unwrap_or_default().to_string())
    }
    /// What ended the work: `"met"`, `"work"` (the budget: the same on any machine) or
    /// `"time"` (the wall-clock safety net: the field then depends on the machine).
    #[getter]
    fn stopped_by(&self) -> PyResult<String> {
        let v = serde_json::to_value(self.report.stopped_by)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(v.as_str().unwrap_or_default().to_string())
    }
    /// The field model solved for (under `model = "auto"`, the one it chose:
    /// `"standard, 2 inversions"`).
    #[getter]
    fn model(&self) -> String {
        self.report.model_label()
    }
    /// The field read as temperatures (`surface_excess_k`, …, `plausible`, `binding`).
    #[getter]
    fn physical<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.report.physical)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }
    /// The command line's JSON for this solve (`mirage solve --json`).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.report)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
    fn __repr__(&self) -> String {
        format!(
            "Solution(converged={}, max_residual_m={:.3e}, termination={:?})",
            self.report.converged, self.report.max_residual_m, self.report.termination
        )
    }
}
