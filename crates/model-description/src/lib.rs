//! FMI 2.0 `modelDescription.xml` as serde types ([`FmiModelDescription`] and the types of
//! [`schema`]), built from a model's variable table ([`model_description`]) and written with
//! quick-xml ([`to_xml`], [`write_xml`]); plus the FMU's `documentation/index.html`
//! ([`documentation_html`]) from the same source.
//!
//! The variable table of [`fmi2::Model`] is the single source of truth: names, value references,
//! causality, variability, units, ranges and descriptions come from [`fmi2::Model::variables`],
//! start values from the getters of a model made by [`fmi2::Model::new`] with a default
//! [`fmi2::InstanceContext`], and the GUID from [`fmi2::guid::guid`], the same function the
//! FMU's `fmi2Instantiate` checks against.
//!
//! Output is deterministic: the same model gives the same bytes, with one deliberate input from
//! the environment: `generationDateAndTime` is written only when `SOURCE_DATE_EPOCH` is set
//! (reproducible-builds convention), as that time.

pub mod check;
pub mod html;
pub mod schema;
mod table;
pub mod time;
pub mod xs;

pub use schema::*;
pub use table::{
    GENERATION_TOOL, default_initial, effective_initial, model_description_at,
    model_description_of, model_structure,
};
pub use time::UtcDateTime;

use fmi2::Model;
use serde::Serialize;
use std::fmt;

/// The XML declaration that starts every written file.
pub const XML_DECLARATION: &str = r#"<?xml version="1.0" encoding="UTF-8"?>"#;

/// What can go wrong writing or reading a modelDescription.
#[derive(Debug)]
pub enum Error {
    /// The description breaks FMI 2.0 rules (see [`check::problems`]); nothing was written.
    Invalid {
        /// `modelName`.
        model: String,
        /// Every problem found.
        problems: Vec<String>,
    },
    /// quick-xml failed to serialize.
    Write {
        /// `modelName`.
        model: String,
        /// The serializer's error.
        source: quick_xml::se::SeError,
    },
    /// The text is not a modelDescription of the shape of [`FmiModelDescription`].
    Read(quick_xml::de::DeError),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Invalid { model, problems } => {
                write!(f, "modelDescription of {model} is not valid FMI 2.0:")?;
                for p in problems {
                    write!(f, "\n  - {p}")?;
                }
                Ok(())
            }
            Error::Write { model, source } => {
                write!(f, "writing the modelDescription of {model}: {source}")
            }
            Error::Read(e) => write!(f, "reading a modelDescription: {e}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Invalid { .. } => None,
            Error::Write { source, .. } => Some(source),
            Error::Read(e) => Some(e),
        }
    }
}

/// The modelDescription of `M`, built from its info and variable table.
///
/// `generationDateAndTime` is `SOURCE_DATE_EPOCH` when that is set to an integer (an unset or
/// unparsable value leaves the attribute out; the packager rejects an unparsable one itself);
/// use [`model_description_at`] to choose.
pub fn model_description<M: Model>() -> FmiModelDescription {
    model_description_at::<M>(UtcDateTime::source_date_epoch().ok().flatten())
}

/// `md` as `modelDescription.xml` text: the XML declaration, then the document indented by two
/// spaces, ending in a newline. Fails with [`Error::Invalid`] listing every problem when `md`
/// breaks a rule of [`check::problems`] (non-finite numbers included), so an invalid
/// description is never written.
pub fn to_xml(md: &FmiModelDescription) -> Result<String, Error> {
    let problems = check::problems(md);
    if !problems.is_empty() {
        return Err(Error::Invalid {
            model: md.model_name.clone(),
            problems,
        });
    }
    let mut out = String::with_capacity(256 * (md.model_variables.variables.len() + 16));
    out.push_str(XML_DECLARATION);
    out.push('\n');
    let mut ser = quick_xml::se::Serializer::new(&mut out);
    ser.indent(' ', 2);
    md.serialize(ser).map_err(|source| Error::Write {
        model: md.model_name.clone(),
        source,
    })?;
    out.push('\n');
    Ok(out)
}

/// Parse modelDescription text written by [`to_xml`] back into the serde types.
pub fn from_xml(xml: &str) -> Result<FmiModelDescription, Error> {
    quick_xml::de::from_str(xml).map_err(Error::Read)
}

/// `modelDescription.xml` of `M`: [`to_xml`] of [`model_description`].
pub fn write_xml<M: Model>() -> Result<String, Error> {
    to_xml(&model_description::<M>())
}

/// `documentation/index.html` of `M`: a self-contained page (inline style, no scripts, no
/// external files) with the model's name, description and [`fmi2::ModelInfo::documentation`],
/// the FMU's facts, a table of every variable (name, value reference, causality, variability,
/// type, unit, min, max, start, description), the units, the enumeration types and the log
/// categories. All text is HTML-escaped.
pub fn documentation_html<M: Model>() -> String {
    html::page(&model_description::<M>(), M::info().documentation)
}

#[cfg(test)]
mod tests;
