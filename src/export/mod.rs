//! Exporters behind one trait per format: IFC4 (hand-written typed STEP) now; IFC4X3, glTF, USD, XLSX, JSON
//! under issues #8 and #9. Point-cloud formats are written by [`crate::cloud::io`].

pub mod guid;
pub mod step;
