//! [`HostError`]: why the host session refused a request from the user or the page.

use crate::dataset::DatasetError;
use crate::explore::ExploreError;

/// A request the host session cannot carry out now, or recorded data that does not fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HostError {
    /// No port is open.
    #[error("not connected")]
    NotConnected,
    /// The port is open but the robot has not announced itself yet.
    #[error("waiting for the robot's HELLO")]
    NoHello,
    /// An explore run owns the robot until it ends or is stopped.
    #[error("an explore run is going on (Stop ends it)")]
    Exploring,
    /// One command at a time: the robot has not answered the last one.
    #[error("the robot is busy with {command}")]
    Busy { command: &'static str },
    /// An explore run of no sequences.
    #[error("explore: expected at least 1 sequence")]
    NoSequences,
    /// The explore settings do not make a controller (steps, step length).
    #[error(transparent)]
    Explore(#[from] ExploreError),
    /// The recorded sequences and the dataset have different layouts.
    #[error(
        "the robot's sequences do not fit this dataset (sensor bearings, steps, maximum range or \
         actions differ)"
    )]
    DatasetMismatch,
    /// No robot has sent a `HELLO` yet, so there is no layout for a dataset.
    #[error("no robot has announced itself yet")]
    NoLayout,
    /// A recorded sequence the dataset refused (the controller never makes one).
    #[error("a recorded sequence was skipped: {0}")]
    Skipped(DatasetError),
}
