pub mod neck; pub mod trajectory; pub mod baseline;
