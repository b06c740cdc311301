//! Human-readable entity names.

use serde::{Deserialize, Serialize};

/// Name component, shown in dumps and error messages.
///
/// ```ron
/// { "Name": "mirror ball", "Sphere": (center: (0, 0, 1), radius: 1) }
/// ```
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Name(pub String);

impl crate::Validate for Name {}
