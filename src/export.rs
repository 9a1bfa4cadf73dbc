//! Exporters behind one trait per format: IFC4 / IFC4X3 (hand-written typed STEP), glTF, USD, XLSX, JSON.
//!
//! Built under issues #5, #8 and #9. Point-cloud formats are written by [`crate::cloud::io`].
