//! IFC GlobalIds: deterministic UUIDv5 from stable keys, compressed to IFC's 22-character base64.
