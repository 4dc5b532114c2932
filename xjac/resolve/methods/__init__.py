"""The other resolution methods (pseudoinverse, gradient projection, damped least squares): their velocity
laws (`methods`) integrated by DOP853 (`integrate`)."""
