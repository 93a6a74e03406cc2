//! What the stage takes in: one pose's cloud as an instrument delivers it.

/// One pose's cloud as an instrument delivers it, mm, instrument frame.
#[derive(Clone, Debug, PartialEq)]
pub enum PoseCloud {
    /// One cloud per phalanx (the laser arm): proximal, medial, distal.
    Labelled([Vec<[f64; 3]>; 3]),
    /// One merged cloud with a colour per point (the white-light pair).
    Coloured {
        points: Vec<[f64; 3]>,
        colours: Vec<[u8; 3]>,
    },
}
