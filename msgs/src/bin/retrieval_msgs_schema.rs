//! Prints the schema of every mirrored type as JSON (for the drift tests):
//! `{ "pkg/msg/Name": [["field", "ros type"], ...], ... }`.
fn main() {
    println!("{}", retrieval_msgs::schemas_json());
}
