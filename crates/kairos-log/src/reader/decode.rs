//! Typed decoding of one topic's messages: JSON parsed as the caller's type, the kairos CDR
//! records decoded bit-exact and handed on through their JSON form.

use std::collections::BTreeMap;

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::LogFile;
use crate::cdr::{CdrError, CdrRecord};
use crate::error::OpenError;
use crate::records::{ArmCommand, ArmState, TbgState};
use crate::schemas;
use crate::walk;

/// How a channel's messages are decoded.
#[derive(Debug, Clone, Copy)]
enum Payload {
    Json,
    ArmState,
    ArmCommand,
    TbgState,
}

/// A record's JSON form (bit-exact: `serde_json` keeps the f64 as it is).
fn json_form(rec: &impl Serialize) -> serde_json::Result<serde_json::Value> {
    serde_json::to_value(rec)
}

impl LogFile {
    /// How the messages of channel `id` are decoded.
    fn payload(&self, id: u16) -> Result<Payload, OpenError> {
        let Some(c) = self.summary.channels.get(&id) else {
            return Err(OpenError::unsupported(
                &self.path,
                &format!("no channel {id}"),
            ));
        };
        let schema = c
            .schema
            .as_ref()
            .map(|s| (s.name.as_str(), s.encoding.as_str()));
        match (c.message_encoding.as_str(), schema) {
            (schemas::MESSAGE_ENCODING, _) => Ok(Payload::Json),
            (schemas::CDR_MESSAGE_ENCODING, Some((name, schemas::CDR_SCHEMA_ENCODING))) => {
                match name {
                    schemas::ARM_STATE_NAME => Ok(Payload::ArmState),
                    schemas::ARM_COMMAND_NAME => Ok(Payload::ArmCommand),
                    schemas::TBG_STATE_NAME => Ok(Payload::TbgState),
                    other => Err(OpenError::unsupported(
                        &self.path,
                        &format!("{}: CDR schema {other:?} is not a kairos record", c.topic),
                    )),
                }
            }
            (encoding, schema) => Err(OpenError::unsupported(
                &self.path,
                &format!(
                    "{}: message encoding {encoding:?} with schema {schema:?}: this reader decodes json and kairos cdr",
                    c.topic
                ),
            )),
        }
    }

    /// The messages of one topic decoded as `T`, in log-time order.
    ///
    /// JSON messages are parsed as `T`. CDR messages (`/arm/<name>/state`, `/command`,
    /// `/tbg`) are decoded into their record ([`ArmState`](crate::ArmState),
    /// [`ArmCommand`](crate::ArmCommand), [`TbgState`](crate::TbgState), bit-exact), which is
    /// then converted to `T` through its JSON form: `T` = the record itself, or any type
    /// that deserialises from the record's JSON (e.g. [`serde_json::Value`]).
    ///
    /// # Errors
    ///
    /// [`OpenError::UnknownTopic`]; [`OpenError::Unsupported`] for an encoding or schema other
    /// than json or kairos cdr; [`OpenError::Corrupt`] for a damaged chunk or CDR message;
    /// [`OpenError::Decode`] when a message is not a `T`.
    pub fn read_topic<T: DeserializeOwned>(&self, topic: &str) -> Result<Vec<T>, OpenError> {
        Ok(self
            .read_topic_timed(topic)?
            .into_iter()
            .map(|(_, v)| v)
            .collect())
    }

    /// [`read_topic`](Self::read_topic), each message with its log time \[ns\].
    ///
    /// # Errors
    ///
    /// As [`read_topic`](Self::read_topic).
    pub fn read_topic_timed<T: DeserializeOwned>(
        &self,
        topic: &str,
    ) -> Result<Vec<(u64, T)>, OpenError> {
        let msgs = self.channel_messages(topic)?;
        let mut payloads = BTreeMap::new();
        for id in self.topic_channels(topic)? {
            payloads.insert(id, self.payload(id)?);
        }
        msgs.iter()
            .enumerate()
            .map(|(index, (id, offset, m))| {
                let decode_err = |source| OpenError::Decode {
                    path: self.path.clone(),
                    topic: walk::one_line(topic),
                    index,
                    source,
                };
                let cdr_err = |e: CdrError| {
                    OpenError::corrupt(
                        &self.path,
                        *offset,
                        format!("{topic} message {index} (in this chunk): CDR: {e}"),
                    )
                };
                let value = match payloads.get(id).copied().unwrap_or(Payload::Json) {
                    Payload::Json => {
                        return serde_json::from_slice(&m.data)
                            .map(|v| (m.log_time, v))
                            .map_err(decode_err);
                    }
                    Payload::ArmState => json_form(&ArmState::from_cdr(&m.data).map_err(cdr_err)?),
                    Payload::ArmCommand => {
                        json_form(&ArmCommand::from_cdr(&m.data).map_err(cdr_err)?)
                    }
                    Payload::TbgState => json_form(&TbgState::from_cdr(&m.data).map_err(cdr_err)?),
                }
                .map_err(decode_err)?;
                T::deserialize(value)
                    .map(|v| (m.log_time, v))
                    .map_err(decode_err)
            })
            .collect()
    }

    /// The messages of one topic as JSON values, in log-time order (CDR records in their
    /// JSON form, as [`read_topic`](Self::read_topic) describes).
    ///
    /// # Errors
    ///
    /// As [`read_topic`](Self::read_topic).
    pub fn json_messages(&self, topic: &str) -> Result<Vec<serde_json::Value>, OpenError> {
        self.read_topic(topic)
    }
}
