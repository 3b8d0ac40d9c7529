#include "common/error.h"
int main() { return 0; }
