/* Placeholder so the area library is never empty; removed when the first source lands. */
typedef int mg_signal_placeholder_;
