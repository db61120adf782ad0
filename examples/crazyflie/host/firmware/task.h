#pragma once
void taskENTER_CRITICAL(void);
void taskEXIT_CRITICAL(void);
UBaseType_t uxTaskGetStackHighWaterMark(TaskHandle_t t);
