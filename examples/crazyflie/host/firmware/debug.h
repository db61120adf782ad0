#pragma once
#include <stdio.h>
#define DEBUG_PRINT(...) printf(__VA_ARGS__)
