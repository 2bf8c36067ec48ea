pub fn x(){}
pub mod fit;
