typedef int mg_bodies_placeholder_; /* placeholder until the first source lands */
