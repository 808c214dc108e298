//! `kairos.read_log`: an MCAP run log read by kairos's own reader (the one `kairos
//! inspect` uses: damaged files are refused, never half-read), each topic's messages in
//! their JSON form with their log times.

use crate::errors::{self, LogError};
use kairos_log::LogFile;
use pyo3::prelude::*;
use std::path::PathBuf;

/// Per topic: the messages' log times [ns] and their records as one JSON array (the CDR
/// records of the arm topics in their JSON form, bit-exact); and the log's metadata.
type Topics = Vec<(String, Vec<u64>, String)>;

/// Per metadata record (`run`, `results`): its name and key-value pairs.
type Metadata = Vec<(String, Vec<(String, String)>)>;

/// Reads every topic of a log; `LogError` (with `.path`) for a file that is not a
/// complete, undamaged kairos log.
#[pyfunction]
pub(crate) fn read_log(py: Python<'_>, path: PathBuf) -> PyResult<(Topics, Metadata)> {
    let read = py.detach(|| -> Result<_, kairos_log::OpenError> {
        let log = LogFile::open(&path)?;
        let mut topics = Vec::new();
        for topic in log.topics() {
            let (times, records): (Vec<u64>, Vec<serde_json::Value>) =
                log.read_topic_timed(&topic)?.into_iter().unzip();
            let json = serde_json::Value::Array(records).to_string();
            topics.push((topic, times, json));
        }
        let metadata = ["run", "results"]
            .into_iter()
            .filter_map(|name| {
                log.metadata(name)
                    .map(|m| (name.to_owned(), m.into_iter().collect()))
            })
            .collect();
        Ok((topics, metadata))
    });
    read.map_err(|e| errors::at_path(py, LogError::new_err(e.to_string()), &path))
}
